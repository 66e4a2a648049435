"""A rotor on two active magnetic bearings: its exact closed-loop poles and loop sensitivities beside ROSS's.

ROSS's ``rotor_amb_example()`` (ross-rotordynamics 2.3.0): a Timoshenko shaft of 52 elements with 19 disks, 318
coordinates (x, y, z, alpha, beta, theta per node), on two magnetic bearings at nodes 12 and 43. Its matrices are
stored in ``tests/data/amb_rotor.npz`` (``tests/data/make_amb_rotor.py`` makes them from ROSS; ROSS is not needed
here). The model: one ``ObjectGenericODE2`` with ROSS's M, its shaft stiffness plus each bearing's negative
stiffness ks on its node's x and y, and its damping C + Omega G (G the gyroscopic matrix, Omega the spin); on each
bearing axis an exumodal PID with ROSS's controller, u = -ki (kp x + kd s / (1 + s / n_f) x) (the current
gain ki times ROSS's Cc(s), k_amp = k_sense = 1), whose filter is a state of the closed loop.

ROSS's ``run_modal(speed)`` replaces each bearing by the stiffness and damping its controller has at one
frequency, the spin's: k(w) = ks + ki Re Cc(i w), c(w) = ki Im Cc(i w) / w at w = Omega. Here ks + ki kp = 0, so
a bearing's stiffness is the derivative path's alone, k(w) = ki kd w^2 / n_f / (1 + (w / n_f)^2): 579 N/m at
500 rad/s but 0.23 N/m at 10 rad/s. A mode at another frequency than the spin meets another bearing, so ROSS's
modes are the exact ones only where a mode's frequency is near the spin; ROSS's four lowest, 10 to 23 rad/s, do
not exist in the closed loop, where the bearings hold the rotor with no static stiffness at all (it floats on
them: its lateral rigid-body modes stay at lambda = 0). The exact poles of the lightly damped modes are checked
against ROSS's own formula evaluated at each mode's own frequency (``own_frequency_pole``).

An Exudyn transient started in the exact 648.7 rad/s mode shows the exact pole, not ROSS's (``transient_pole``).
``python examples/amb_rotor.py`` prints the comparison (the README has it) and writes each bearing axis's
sensitivity to ``amb_rotor.rrd``. As a model script: ``exumodal modes examples/amb_rotor.py
--param speed=1200``.
"""

from pathlib import Path

import numpy as np
from exudyn.itemInterface import MarkerNodeCoordinate, NodeGenericODE2, ObjectGenericODE2

import exumodal
import exumodal.rerun

DATA = Path(__file__).resolve().parents[1] / "tests" / "data" / "amb_rotor.npz"
#: the spin [rad/s] of ROSS's run_modal the data holds
SPEED = 500.0
#: the frequencies of the sensitivities [Hz] (ROSS's chirp estimate has bins up to 4900 Hz)
SENSITIVITY_HZ = np.geomspace(0.1, 5000.0, 600)


def load(data=DATA):
    """The stored ROSS data as a dict of arrays (see tests/data/make_amb_rotor.py)."""
    with np.load(data) as stored:
        return {name: stored[name] for name in stored.files}


def bearing_axes(data):
    """(name, bearing index, global coordinate) of each bearing axis: ``amb0_x``, ``amb0_y``, ``amb1_x``, ``amb1_y``."""
    return [(f"amb{b}_{'xy'[a]}", b, int(dof)) for b, dofs in enumerate(data["amb_dofs"]) for a, dof in enumerate(dofs)]


def build(mbs, *, speed=SPEED, data=DATA):
    """Add the rotor spinning at ``speed`` [rad/s] on its two magnetic bearings, each axis PID-controlled, to ``mbs``.

    Returns
    -------
    dict
        ``node`` (the ``NodeGenericODE2`` of the 318 coordinates), ``controllers`` (name -> PIDController) and
        ``data`` (the stored arrays).
    """
    data = load(data)
    n = data["M"].shape[0]
    stiffness = data["K_mech"].copy()
    for _, b, dof in bearing_axes(data):
        stiffness[dof, dof] += data["amb_ks"][b]  # the magnet pulls the rotor towards it: a negative stiffness
    node = mbs.AddNode(NodeGenericODE2(referenceCoordinates=[0.0] * n, initialCoordinates=[0.0] * n, initialCoordinates_t=[0.0] * n, numberOfODE2Coordinates=n))
    mbs.AddObject(ObjectGenericODE2(nodeNumbers=[node], massMatrix=data["M"], stiffnessMatrix=stiffness, dampingMatrix=data["C_mech"] + speed * data["G"]))
    controllers = {}
    for name, b, dof in bearing_axes(data):
        gain = data["amb_ki"][b] * data["amb_k_amp"][b, 0] * data["amb_k_sense"][b, 0]  # force per unit of Cc's output
        marker = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=dof))
        controllers[name] = exumodal.PIDController(mbs, sensor=marker, kp=gain * data["amb_kp"][b], ki=gain * data["amb_ki_pid"][b],
                                                   kd=gain * data["amb_kd"][b], derivative_filter=1.0 / data["amb_n_f"][b], name=name)
    return dict(node=node, controllers=controllers, data=data)


def whirl(shapes, eigenvalues):
    """Per mode ``"forward"`` (its nodes' lateral orbits go round in the spin's sense, +z), ``"backward"``, or ``""``
    (a real eigenvalue, or no lateral motion): the sign of sum over nodes of Im(phi_x conj(phi_y)) for Im lambda > 0."""
    x, y = shapes[0::6], shapes[1::6]
    sense = np.sign(eigenvalues.imag) * np.sum(np.imag(x * np.conj(y)), axis=0)
    size = np.sum(np.abs(x) ** 2 + np.abs(y) ** 2, axis=0)
    return ["" if value.imag == 0 or abs(h) <= 1e-6 * max(s, 1e-300) else "forward" if h > 0 else "backward"
            for value, h, s in zip(eigenvalues, sense, size)]


def bearing_coefficients(data, b, omega):
    """ROSS's equivalent stiffness and damping of bearing b at omega [rad/s]: ks + ki Re Cc(i w), ki Im Cc(i w) / w."""
    cc = data["amb_kp"][b] + data["amb_ki_pid"][b] / (1j * omega) + data["amb_kd"][b] * 1j * omega / (1 + 1j * omega / data["amb_n_f"][b])
    gain = data["amb_ki"][b] * data["amb_k_amp"][b, 0] * data["amb_k_sense"][b, 0]
    return data["amb_ks"][b] + gain * cc.real, gain * cc.imag / omega


def frozen_bearing_system(data, speed, omega):
    """M, D, K of ROSS's model with the bearings' coefficients at omega [rad/s] (ROSS's run_modal takes omega = speed)."""
    stiffness, damping = data["K_mech"].copy(), data["C_mech"] + speed * data["G"]
    for _, b, dof in bearing_axes(data):
        k, c = bearing_coefficients(data, b, omega)
        stiffness[dof, dof] += k
        damping[dof, dof] += c
    return exumodal.LinearizedSystem(M=data["M"], D=damping, K=stiffness)


def own_frequency_pole(data, speed, start, tolerance=1e-10, iterations=100):
    """The pole of ROSS's model whose bearings are evaluated at the pole's own damped frequency: the fixed point
    lambda = the eigenvalue nearest lambda of the model with the bearings at |Im lambda|, from ``start``."""
    value = complex(start)
    for _ in range(iterations):
        frozen = frozen_bearing_system(data, speed, abs(value.imag)).to_sparse()
        new = complex(exumodal.solve_modes(frozen, 1, sigma=value, which="nearest").eigenvalues[0])
        if abs(new - value) <= tolerance * abs(value):
            return new
        value = new
    raise RuntimeError(f"the own-frequency pole from {start} did not settle in {iterations} iterations (last {value})")


#: a ROSS mode and the nearest exact pole further apart than this (relative) are different modes
SAME_MODE = 1e-2


def compare(speed=SPEED, data=DATA):
    """The exact closed-loop modes at ``speed`` beside ROSS's run_modal (at the stored data's speed only) and each
    bearing axis's sensitivity.

    Returns
    -------
    rows : list of dict
        Per ROSS mode: ``ross`` (its eigenvalue, refined from ROSS's matrices), ``ross_whirl``, and where the exact
        closed loop has it (nearest pole within ``SAME_MODE``): ``exact``, ``exact_mode`` (its number), ``exact_whirl``,
        ``gap`` (relative to ROSS's), ``own`` (ROSS's model with the bearings at the mode's own frequency) and
        ``own_gap`` (relative to the exact pole); else those are None.
    loops : dict
        Bearing axis name -> LoopSensitivity, at the speed of ROSS's sensitivity estimate (0), on
        ``SENSITIVITY_HZ`` and ROSS's frequency bins.
    exact : ModalResult
        The closed loop's modes.
    """
    import exudyn as exu

    mbs = exu.SystemContainer().AddSystem()
    source = data
    model = build(mbs, speed=speed, data=source)
    data = model["data"]
    if speed != float(data["modal_speed"]):
        raise ValueError(f"the stored ROSS modes are at {float(data['modal_speed'])} rad/s, not {speed}")
    exact = exumodal.modal_analysis(mbs)
    mechanical = [i for i, label in enumerate(exact.labels) if label.node == int(model["node"])]
    senses = whirl(exact.shapes[mechanical], exact.eigenvalues)
    rows = []
    for value, ross_whirl in zip(data["modal_evalues_refined"], data["modal_whirl"]):
        row = dict(ross=complex(value), ross_whirl=str(ross_whirl).lower().replace("none", ""), exact=None, exact_mode=None, exact_whirl=None,
                   gap=None, own=None, own_gap=None)
        nearest = int(np.argmin(np.abs(exact.eigenvalues - value)))
        pole = complex(exact.eigenvalues[nearest])
        if abs(pole - value) <= SAME_MODE * abs(value):
            own = own_frequency_pole(data, speed, value)
            row.update(exact=pole, exact_mode=nearest + 1, exact_whirl=senses[nearest], gap=abs(pole - value) / abs(value), own=own,
                       own_gap=abs(own - pole) / abs(pole))
        rows.append(row)
    # the loops at the speed of ROSS's chirp estimate (its test's, 0), on a grid with ROSS's bins
    still = exu.SystemContainer().AddSystem()
    build(still, speed=float(data["senstest_speed"]), data=source)
    grid = np.union1d(SENSITIVITY_HZ, data["senstest_freq"][1:])
    loops = {name: exumodal.sensitivity(still, name, grid) for name in model["controllers"]}
    return rows, loops, exact


def transient_pole(near=648.7j, speed=SPEED, data=DATA, t_end=0.05, step=1e-5, amplitude=1e-5):
    """The pole an Exudyn transient shows, started in the exact closed-loop mode nearest ``near`` [1/s].

    The initial state is ``amplitude`` times the mode's shape, every coordinate of it (the controllers' filter
    states too: without them the transient starts off the mode); Exudyn integrates (generalized-alpha, no numerical
    damping); the pole is identified from the bearing 0 node's x and y velocities.

    Returns
    -------
    identified, exact, mapped : complex
        The transient's pole, the mode's exact eigenvalue, and that mapped through the integrator's own
        root, z = (1 + lambda h / 2) / (1 - lambda h / 2), lambda_h = log(z) / h (its period error at the step).
    """
    import exudyn as exu

    mbs = exu.SystemContainer().AddSystem()
    model = build(mbs, speed=speed, data=data)
    modes = exumodal.modal_analysis(mbs)
    k = int(np.argmin(np.abs(modes.eigenvalues - near)))
    value, shape = complex(modes.eigenvalues[k]), modes.shapes[:, k] / np.abs(modes.shapes[:, k]).max() * amplitude
    for node in sorted({label.node for label in modes.labels}):
        rows = [i for i, label in enumerate(modes.labels) if label.node == node]
        mbs.SetNodeParameter(node, "initialCoordinates", list(shape[rows].real))
        mbs.SetNodeParameter(node, "initialCoordinates_t", list((value * shape[rows]).real))
    history = exumodal.simulate(mbs, t_end, step)
    columns = [history.column(exumodal.CoordinateLabel(int(model["node"]), dof)) for dof in model["data"]["amb_dofs"][0]]
    poles = exumodal.identify_modes(history.time, history.velocities[:, columns]).eigenvalues
    identified = complex(poles[np.argmin(np.abs(poles - value))])
    mapped = np.log((1 + value * step / 2) / (1 - value * step / 2)) / step
    return identified, value, complex(mapped)


def _decade(x):
    """The power of ten at or above x: an agreement at the identification's rounding level, stated as a bound that
    does not change with the last digit of the machine's arithmetic."""
    return 10.0 ** np.ceil(np.log10(x))


def transient_report(identified, value, mapped, data):
    """transient_pole's result as text."""
    ross = complex(data["modal_evalues_refined"][4])
    return (f"an Exudyn transient started in the exact mode at {value.imag:.4f} rad/s (step 1e-5 s, 0.05 s) shows {identified.real:.5f}"
            f"{identified.imag:+.5f}i [1/s]:\n within {_decade(abs(identified - mapped) / abs(value)):.0e} of the exact pole through the integrator's root,"
            f" {abs(identified - value) / abs(value):.1e} from the exact pole (the step's period error), {abs(identified - ross) / abs(value):.1e} from ROSS's")


def log_decrement(value):
    return -2 * np.pi * value.real / abs(value.imag) if value.imag else np.inf


#: poles closer than this (relative) are one pole: the axial and torsional modes, which no bearing touches, agree with
#: ROSS's to 1e-8, a figure that changes with the machine's LAPACK
_SAME = 1e-7


def _apart(gap):
    return f"< {_SAME:.0e}" if gap < _SAME else f"{gap:.1e}"


def report(rows, loops, exact, data):
    """The comparison as text."""
    lines = [f"ROSS's rotor_amb_example at {SPEED:g} rad/s: ROSS's run_modal (the bearings' k, c at w = spin) beside the exact closed loop",
             f"{'ROSS wd [rad/s]':>16} {'log dec':>8} {'whirl':>9} | {'exact wd [rad/s]':>17} {'log dec':>8} {'whirl':>9} {'mode':>5} | "
             f"{'apart':>8} | {'own-w apart':>11}"]
    for row in rows:
        ross = row["ross"]
        left = f"{ross.imag:16.4f} {log_decrement(ross):8.4f} {row['ross_whirl'] or '-':>9} | "
        if row["exact"] is None:
            lines.append(left + "no such mode in the closed loop")
            continue
        pole = row["exact"]
        lines.append(left + f"{abs(pole.imag):17.3f} {log_decrement(pole):8.4f} {row['exact_whirl'] or '-':>9} {row['exact_mode']:5d} | "
                     f"{_apart(row['gap']):>8} | {_apart(row['own_gap']):>11}")
    zero = exact.eigenvalues[np.array(exact.kinds) == "rigid"]
    low = [value for value, kind in zip(exact.eigenvalues, exact.kinds) if kind != "rigid" and abs(value) < 30]
    lines += [
        "(apart: |lambda_exact - lambda_ROSS| / |lambda_ROSS|; own-w apart: the exact pole against ROSS's model with the",
        f" bearings evaluated at the mode's own frequency instead of the spin's; < {_SAME:.0e}: the same pole to the solvers' rounding)",
        f"the exact closed loop's lowest poles: {len(zero)} at lambda = 0 within their error bounds (the lateral rigid-body motions,",
        " which the bearings do not hold statically as ks + ki kp = 0, and the axial and torsional ones), then "
        + ", ".join(f"{value.real:.4g}{value.imag:+.3g}i" for value in low) + " [1/s]",
        f"loop sensitivity of each bearing axis at {float(data['senstest_speed']):g} rad/s, {SENSITIVITY_HZ[0]:g} to {SENSITIVITY_HZ[-1]:g} Hz and at ROSS's bins,"
        f" beside ROSS's chirp estimate (t_max {float(data['senstest_t_max']):g} s, dt {float(data['senstest_dt']):g} s: bins {1 / float(data['senstest_t_max']):g} Hz apart)",
    ]
    bins = data["senstest_freq"][1:]
    for name, loop in loops.items():
        b, a = int(name[3]), "xy".index(name[-1])
        at_bins = np.abs(loop.S[np.isin(loop.frequencies_hz, bins), 0, 0])
        edge = " (the grid's low end: |S| grows without bound towards 0 Hz, where the rigid-body poles are)" if loop.peak_at_grid_edge else ""
        lines.append(f"  {name}: max|S| {loop.max_abs:.4g} at {loop.max_frequency_hz:.4g} Hz{edge}, zone {loop.zone}; at ROSS's bins "
                     f"{bins[0]:g}-{bins[-1]:g} Hz exact |S| {at_bins.min():.4f}-{at_bins.max():.4f}, ROSS's "
                     f"{np.abs(data['senstest_S'][b, a, 1:]).min():.4f}-{np.abs(data['senstest_S'][b, a, 1:]).max():.4f}; "
                     f"ROSS's max|S| {data['senstest_max_abs'][b, a]:.10f} at {data['senstest_f_at_max'][b, a]:g} Hz")
    return "\n".join(lines)


def main(rrd=None):
    rows, loops, exact = compare()
    data = load()
    print(report(rows, loops, exact, data))
    print(transient_report(*transient_pole(), data))
    if rrd is not None and (stream := exumodal.rerun.open_file(rrd, owner="amb_rotor")) is not None:  # None: RERUN=off
        for loop in loops.values():  # a tab per bearing axis
            exumodal.rerun.log_sensitivity(loop, stream)
        stream.disconnect()
        print(f"written to {rrd} (replay: rerun {rrd})")
    return rows, loops, exact


if __name__ == "__main__":
    main(rrd="amb_rotor.rrd")
