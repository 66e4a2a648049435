"""Models of Exudyn's own test suite, rebuilt as builder functions for tests/test_exudyn_models.py.

The originals are scripts in ``main/pythonDev/TestModels/`` of
https://github.com/jgerstmayr/EXUDYN (read at commit e44aca1b, 2026-08-05);
each builder names its script. These are exumodal's own code: plain functions
that add items to an ``mbs``, parameters as keyword arguments in SI units with
the originals' values as defaults, no module-level state, no graphics (the
scripts' rendering and plotting are left out) and, on Exudyn 1.13,
``itemNumbers=`` where the scripts pass ``bodyNumbers=`` / ``bodyOrNodeList=``.
Each returns a dict of handles and the derived quantities its closed form needs.
"""

from pathlib import Path

import exudyn as exu
import numpy as np
from exudyn.FEM import FEMinterface, ObjectFFRFreducedOrderInterface
from exudyn.itemInterface import (
    LoadCoordinate,
    MarkerBodyPosition,
    MarkerBodyRigid,
    MarkerNodeCoordinate,
    MarkerNodeRigid,
    MarkerSuperElementPosition,
    NodePoint,
    NodePoint2DSlope1,
    NodePointGround,
    ObjectANCFCable2D,
    ObjectConnectorCartesianSpringDamper,
    ObjectConnectorCoordinate,
    ObjectConnectorCoordinateSpringDamper,
    ObjectGround,
    ObjectJointGeneric,
    ObjectMassPoint,
    VObjectConnectorCartesianSpringDamper,
    VObjectJointGeneric,
)
from exudyn.rigidBodyUtilities import InertiaCuboid, RotationMatrixY, RotationMatrixZ
from exudyn.shells import ShellMesh

#: the rotor disc of objectFFRFreducedOrderTest.py: Abaqus mesh and matrices from the script's testData/
ROTOR_DISC_DATA = Path(__file__).parent / "data" / "exudyn_rotor_disc"


def ancf_cable(mbs, *, length=2.0, n_elements=32, youngs_modulus=2.07e11, density=7800.0, width=0.01, height=0.01, axial_stiffness_factor=0.1):
    """A free-free straight ANCF cable (ObjectANCFCable2D) along x: computeODE2EigenvaluesTest.py.

    The axial stiffness is ``axial_stiffness_factor`` E A (the script's 0.1),
    with reduced-order integration as there.
    """
    area = width * height
    bending_stiffness = youngs_modulus * width * height**3 / 12.0
    element_length = length / n_elements
    nodes = [mbs.AddNode(NodePoint2DSlope1(referenceCoordinates=[i * element_length, 0.0, 1.0, 0.0])) for i in range(n_elements + 1)]
    for first, second in zip(nodes[:-1], nodes[1:]):
        mbs.AddObject(
            ObjectANCFCable2D(
                length=element_length,
                massPerLength=density * area,
                bendingStiffness=bending_stiffness,
                axialStiffness=axial_stiffness_factor * youngs_modulus * area,
                nodeNumbers=[first, second],
                useReducedOrderIntegration=True,
            )
        )
    return dict(nodes=nodes, bending_stiffness=bending_stiffness, mass_per_length=density * area)


def constrained_mass_spring_damper(mbs, *, mass=1.6, stiffness=4000.0, damping=8.0, force=80.0, initial_displacement=-0.08, initial_velocity=1.0):
    """A 3-D mass point at x = 0.5 m, y and z held by coordinate constraints, x on a spring-damper to ground.

    The first model of complexEigenvaluesTest.py, with its constant force and
    initial state.
    """
    node = mbs.AddNode(NodePoint(referenceCoordinates=[0.5, 0.0, 0.0], initialCoordinates=[initial_displacement, 0.0, 0.0], initialVelocities=[initial_velocity, 0.0, 0.0]))
    mbs.AddObject(ObjectMassPoint(mass=mass, nodeNumber=node))
    ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=mbs.AddNode(NodePointGround()), coordinate=0))
    x, y, z = (mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=i)) for i in range(3))
    mbs.AddObject(ObjectConnectorCoordinateSpringDamper(markerNumbers=[ground, x], stiffness=stiffness, damping=damping))
    for held in (y, z):
        mbs.AddObject(ObjectConnectorCoordinate(markerNumbers=[ground, held]))
    mbs.AddLoad(LoadCoordinate(markerNumber=x, load=force))
    return dict(node=node)


def _bar_inertia(length, width, height, density):
    """The bar of computeODE2AEeigenvaluesTest.py and complexEigenvaluesTest.py: long in x, thin in y."""
    return InertiaCuboid(density=density, sideLengths=[length, height, width])


def bar_pivot_inertia(*, length=0.1, width=0.01, height=0.001, density=5000.0):
    """The bar's moment of inertia about z through its end [kg m^2] (the hinge of :func:`hinged_bar`)."""
    return _bar_inertia(length, width, height, density).Translated([-length / 2, 0.0, 0.0]).Inertia()[2, 2]


def hinged_bar(
    mbs, *, length=0.1, width=0.01, height=0.001, density=5000.0, stiffness=10.0, damping=0.0, anchor_depth=0.02, spring_offset=0.02,
    node_type=exu.NodeType.RotationEulerParameters,
):
    """A rigid bar hinged at the origin (free about z), its tip held in y by a spring to ground.

    The spring (a Cartesian spring-damper with stiffness and damping in y
    only) runs from the ground point (length, -anchor_depth) to the tip; its
    y force is stiffness (y_tip + anchor_depth - spring_offset). Unstretched
    (spring_offset = anchor_depth, the default) it is computeODE2AEeigenvaluesTest.py's
    first model; spring_offset = 0.018 m and damping are complexEigenvaluesTest.py's second.
    """
    inertia = _bar_inertia(length, width, height, density)
    ground = mbs.CreateGround(show=False)
    bar = mbs.CreateRigidBody(inertia=inertia, referencePosition=[length / 2, 0.0, 0.0], nodeType=node_type, show=False)
    mbs.CreateGenericJoint(itemNumbers=[ground, bar], position=[0.0, 0.0, 0.0], constrainedAxes=[1, 1, 1, 1, 1, 0], show=False)
    anchor = mbs.AddMarker(MarkerBodyRigid(bodyNumber=ground, localPosition=[length, -anchor_depth, 0.0]))
    tip = mbs.AddMarker(MarkerBodyRigid(bodyNumber=bar, localPosition=[length / 2, 0.0, 0.0]))
    mbs.AddObject(
        ObjectConnectorCartesianSpringDamper(
            markerNumbers=[anchor, tip],
            stiffness=[0.0, stiffness, 0.0],
            damping=[0.0, damping, 0.0],
            offset=[0.0, spring_offset, 0.0],
            visualization=VObjectConnectorCartesianSpringDamper(show=False),
        )
    )
    return dict(bar=bar, pivot_inertia=bar_pivot_inertia(length=length, width=width, height=height, density=density))


def gravity_loaded_mechanism(mbs, *, length=0.1, width=0.01, height=0.001, density=5000.0, stiffness=1e3, damping=1e-2, gravity=9.81, node_type=exu.NodeType.RotationEulerParameters):
    """Two bars under gravity: the second model ("mechanism") of computeODE2AEeigenvaluesTest.py.

    Bar 0 is hinged at the origin (free about z); bar 1, turned by
    RotZ(-pi/4) RotY(pi/4), is joined to bar 0's tip by a generic joint that
    leaves two rotations free; a Cartesian spring-damper holds bar 1's far
    tip at its reference position. The reference configuration is not in
    equilibrium under gravity.
    """
    inertia = _bar_inertia(length, width, height, density)
    half = np.array([length / 2, 0.0, 0.0])
    turn = RotationMatrixZ(-0.25 * np.pi) @ RotationMatrixY(0.25 * np.pi)
    ground = mbs.CreateGround(show=False)
    bar0 = mbs.CreateRigidBody(inertia=inertia, referencePosition=half, gravity=[0.0, -gravity, 0.0], nodeType=node_type, show=False)
    bar1 = mbs.CreateRigidBody(
        inertia=inertia, referencePosition=2 * half + turn @ half, referenceRotationMatrix=turn, gravity=[0.0, -gravity, 0.0], nodeType=node_type, show=False
    )
    mbs.CreateGenericJoint(itemNumbers=[ground, bar0], position=[0.0, 0.0, 0.0], constrainedAxes=[1, 1, 1, 1, 1, 0], show=False)
    tip0 = mbs.AddMarker(MarkerBodyRigid(bodyNumber=bar0, localPosition=half))
    root1 = mbs.AddMarker(MarkerBodyRigid(bodyNumber=bar1, localPosition=-half))
    mbs.AddObject(
        ObjectJointGeneric(
            markerNumbers=[root1, tip0], constrainedAxes=[1, 1, 1, 1, 0, 0], rotationMarker0=np.eye(3), rotationMarker1=np.eye(3), visualization=VObjectJointGeneric(show=False)
        )
    )
    mbs.CreateCartesianSpringDamper(
        itemNumbers=[bar1, ground], localPosition0=half, localPosition1=2 * half + turn @ (2 * half), stiffness=[stiffness] * 3, damping=[damping] * 3, show=False
    )
    return dict(bars=(bar0, bar1))


def ancf_thin_plate(mbs, *, n_elements=4, side=1.0, youngs_modulus=2e10, poissons_ratio=0.3, density=7800.0, thickness=0.02, simply_supported=False):
    """A square ANCF thin plate (Exudyn's ShellMesh, ObjectANCFThinPlate) in the x-y plane.

    The eigenmode cases of ANCFThinPlateTests.py: free-free, or simply
    supported by a spherical joint to ground at every boundary node.
    """
    corner, dx, dy = np.zeros(3), np.array([side, 0.0, 0.0]), np.array([0.0, side, 0.0])
    mesh = ShellMesh(
        vertices=[corner, corner + dx, corner + dx + dy, corner + dy],
        numberOfElementsX=n_elements,
        numberOfElementsY=n_elements,
        youngsModulus=youngs_modulus,
        poissonsRatio=poissons_ratio,
        density=density,
        thickness=thickness,
    )
    mesh.CreateANCFThinPlateElements(mbs)
    if simply_supported:
        ground = mbs.CreateGround(show=False)
        for node in mesh.boundaryNodeNumbers["all"]:
            mbs.CreateSphericalJoint(itemNumbers=[ground, mbs.AddMarker(MarkerNodeRigid(nodeNumber=node))], show=False)
    plate_stiffness = youngs_modulus * thickness**3 / (12.0 * (1.0 - poissons_ratio**2))
    return dict(mesh=mesh, plate_stiffness=plate_stiffness, mass_per_area=density * thickness)


def rotor_disc_fem(*, stiffness_factor=1e-2, unbalance=0.1, n_modes=8):
    """The rotor disc's FEM model and its free-free modal basis, as objectFFRFreducedOrderTest.py prepares it.

    Abaqus mesh, mass and stiffness from ``ROTOR_DISC_DATA``, stiffness
    scaled by ``stiffness_factor``, a point mass ``unbalance`` [kg] at the
    node (0, 0.19598444, 0.15), ``n_modes`` eigenmodes without the 6 rigid
    ones. The script uses Exudyn's sparse eigen-solver, whose random start
    vector changes the basis slightly from run to run; the dense one here
    spans the same modes and repeats exactly.
    """
    fem = FEMinterface()
    fem.ImportFromAbaqusInputFile(str(ROTOR_DISC_DATA / "rotorDiscTest.inp"), typeName="Instance", name="rotor-1")
    fem.ReadMassMatrixFromAbaqus(str(ROTOR_DISC_DATA / "rotorDiscTestMASS1.mtx.gz"))  # numpy reads .gz itself
    fem.ReadStiffnessMatrixFromAbaqus(str(ROTOR_DISC_DATA / "rotorDiscTestSTIF1.mtx.gz"))
    fem.ScaleStiffnessMatrix(stiffness_factor)
    fem.AddNodeMass(fem.GetNodeAtPoint(point=[0.0, 0.19598444, 0.15]), unbalance)
    fem.ComputeEigenmodes(n_modes, excludeRigidBodyModes=6, useSparseSolver=False)
    return fem


def cms_rotor(mbs, fem, *, spin=0.0, bearing_stiffness=2e8, bearing_damping=2e6, length=0.5):
    """The rotor of objectFFRFreducedOrderTest.py: an ObjectFFRFreducedOrder (CMS) body on two spring bearings.

    ``fem`` from :func:`rotor_disc_fem`. Each bearing is a Cartesian
    spring-damper from the mean position of the mesh nodes in the plane
    z = 0 (stiff in x, y, z) or z = length (x, y only; damped in all three)
    to ground. The rotor spins at ``spin`` [rad/s] about z initially (the
    script: 50 Hz).
    """
    rotor = ObjectFFRFreducedOrderInterface(fem).AddObjectFFRFreducedOrder(mbs, positionRef=[0.0, 0.0, 0.0], initialAngularVelocity=[0.0, 0.0, spin])
    ground = mbs.AddObject(ObjectGround())
    for z, axial in ((0.0, 1.0), (length, 0.0)):
        nodes = fem.GetNodesInPlane([0.0, 0.0, z], [0.0, 0.0, 1.0])
        bearing = mbs.AddMarker(
            MarkerSuperElementPosition(bodyNumber=rotor["oFFRFreducedOrder"], meshNodeNumbers=np.array(nodes), weightingFactors=np.full(len(nodes), 1.0 / len(nodes)))
        )
        seat = mbs.AddMarker(MarkerBodyPosition(bodyNumber=ground, localPosition=[0.0, 0.0, z]))
        mbs.AddObject(
            ObjectConnectorCartesianSpringDamper(
                markerNumbers=[bearing, seat], stiffness=[bearing_stiffness, bearing_stiffness, axial * bearing_stiffness], damping=[bearing_damping] * 3
            )
        )
    return dict(modal_node=int(rotor["nGenericODE2"]), reference_node=int(rotor["nRigidBody"]))
