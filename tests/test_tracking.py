"""Mode tracking (exumodal.tracking): crossing modes keep their identity, veering modes follow their branches.

The references are closed forms of two oscillators of unit mass: uncoupled
(stiffnesses k1 and k2, eigenvalues i sqrt(k1), i sqrt(k2), shapes e1, e2)
and coupled by a spring c (the eigenvalues of [[k1 + c, -c], [-c, k2 + c]]);
the MAC against its definition |a^H b|^2 / ((a^H a) (b^H b)) written out.
"""

import dataclasses

import numpy as np
import pytest
from numpy.testing import assert_allclose

import exumodal
from exumodal.tracking import follow, in_track_order, mac, track_modes

K1 = 100.0


def two_oscillators(k2, coupling=0.0, damping=(0.0, 0.0)):
    """The modes of two unit masses on springs k1 = 100 and k2, joined by a spring ``coupling``."""
    K = np.array([[K1 + coupling, -coupling], [-coupling, k2 + coupling]])
    return exumodal.solve_modes(exumodal.LinearizedSystem(M=np.eye(2), D=np.diag(damping), K=K))


def tracked(results, attribute="eigenvalues"):
    """(points x tracks) of a per-mode attribute in track order, NaN where a track has no mode."""
    order = track_modes(results)
    values = np.full(order.shape, np.nan, dtype=complex)
    for i, (result, row) in enumerate(zip(results, order)):
        values[i, row >= 0] = getattr(result, attribute)[row[row >= 0]]
    return values


def coupled_eigenvalues(k2, coupling):
    """Lower and upper branch i omega of the coupled pair, closed form."""
    mean, half = (K1 + k2) / 2 + coupling, np.hypot((k2 - K1) / 2, coupling)
    return 1j * np.sqrt(mean - half), 1j * np.sqrt(mean + half)


def test_mac_against_hand_values():
    a = np.array([[1.0, 0.0], [0.0, 1.0]])
    b = np.array([[2j, 1.0], [0.0, 1.0]])  # b0 = 2i a0; b1 at 45 degrees
    assert_allclose(mac(a, b), [[1.0, 0.5], [0.0, 0.5]], atol=1e-15)
    assert_allclose(mac(a, np.zeros((2, 1))), [[0.0], [0.0]])


def hand_mac(a, b):
    """|a^H b|^2 / ((a^H a) (b^H b)) of two shape vectors: the MAC's definition, written out with numpy.vdot (which conjugates a)."""
    a, b = np.asarray(a, dtype=complex), np.asarray(b, dtype=complex)
    return abs(np.vdot(a, b)) ** 2 / (np.vdot(a, a).real * np.vdot(b, b).real)


@pytest.mark.parametrize(
    "a, b, expected",
    [
        ([1.0, 1j], [1.0, 1j], 1.0),  # a^H b = 1 + (-i)(i) = 2; without the conjugate a^T b = 1 + i^2 = 0
        ([1.0, 1j], [1.0, -1j], 0.0),  # a^H b = 1 + (-i)(-i) = 0: orthogonal; without the conjugate |a^T b| = 2: MAC 1
        ([1.0, 1j], [1.0, 0.0], 0.5),
        ([1.0 + 1j, 2.0 - 1j, 0.5j], [0.3 - 2j, 1.0 + 1j, -1.0], None),  # general complex shapes: the hand formula
    ],
    ids=["parallel-complex", "orthogonal-complex", "half", "general"],
)
def test_mac_of_complex_shapes_is_the_hermitian_formula(a, b, expected):
    """MAC = |a^H b|^2 / ((a^H a) (b^H b)) on complex shapes (Allemang, "The modal assurance criterion: twenty years
    of use and abuse", Sound and Vibration 37(8), 2003: the Hermitian product of complex modal vectors), against
    the definition written out and the values by hand; 1e-14 absolute, round-off of products of order-1 numbers."""
    reference = hand_mac(a, b)
    if expected is not None:
        assert_allclose(reference, expected, atol=1e-15)  # the hand value checks the hand formula
    assert_allclose(mac(np.array(a)[:, None], np.array(b)[:, None]), [[reference]], rtol=0, atol=1e-14)
    assert_allclose(mac(np.array(b)[:, None], np.array(a)[:, None]), [[reference]], rtol=0, atol=1e-14)  # symmetric


@pytest.mark.parametrize("angle", [0.3, np.pi / 2, 2.5, -1.1], ids=["0.3rad", "quarter-turn", "2.5rad", "-1.1rad"])
def test_mac_is_invariant_under_complex_scaling(angle):
    """A mode shape is defined up to a complex factor: MAC(a, c b) = MAC(a, b) for c = 3 e^(i t), and a shape with
    itself rotated by e^(i t) has MAC 1 (1e-14 absolute: round-off)."""
    rng = np.random.default_rng(7)
    a = rng.standard_normal((4, 3)) + 1j * rng.standard_normal((4, 3))
    b = rng.standard_normal((4, 2)) + 1j * rng.standard_normal((4, 2))
    factor = 3.0 * np.exp(1j * angle)
    expected = np.array([[hand_mac(a[:, i], b[:, j]) for j in range(2)] for i in range(3)])
    assert_allclose(mac(a, b), expected, rtol=0, atol=1e-14)
    assert_allclose(mac(a, factor * b), expected, rtol=0, atol=1e-14)
    assert_allclose(np.diag(mac(a, factor * a)), 1.0, rtol=0, atol=1e-14)


def test_mac_refuses_different_coordinates():
    with pytest.raises(exumodal.ParameterError, match="same number of rows"):
        mac(np.eye(2), np.eye(3))


@pytest.mark.parametrize(
    "k2_values, damping",
    [
        (np.linspace(50.0, 150.0, 21), (0.0, 0.0)),  # the crossing at k2 = 100 is a grid point: a repeated eigenvalue
        (np.linspace(50.0, 150.0, 20), (0.0, 0.0)),
        (np.linspace(50.0, 150.0, 21), (0.2, 0.6)),
        (np.linspace(150.0, 50.0, 7), (0.2, 0.6)),
    ],
    ids=["undamped, repeated at a point", "undamped", "damped", "damped, coarse, downwards"],
)
def test_crossing_modes_keep_their_identity(k2_values, damping):
    """Uncoupled oscillators: one track is always mass 1's (lambda of k1 = 100), the other mass 2's (of k2), at every point (1e-12)."""
    results = [two_oscillators(k2, damping=damping) for k2 in k2_values]
    values = tracked(results)
    assert values.shape == (len(k2_values), 2)
    exact = lambda k, c: -c / 2 + 1j * np.sqrt(k - c**2 / 4)  # noqa: E731
    first_is_mass_1 = np.isclose(values[0, 0], exact(K1, damping[0]))
    mass_1, mass_2 = (0, 1) if first_is_mass_1 else (1, 0)
    assert_allclose(values[:, mass_1], exact(K1, damping[0]), rtol=1e-12)
    assert_allclose(values[:, mass_2], exact(k2_values, damping[1]), rtol=1e-12)
    # the frequency order changes at the crossing: the tracks are not the modes' numbers
    order = track_modes(results)
    assert set(order[:, 0]) == {0, 1}


def test_resolved_veering_follows_the_branches():
    """Coupling c = 1, k2 through k1 in steps of 0.25 (the veering is 2c wide): the tracks stay on the lower and upper
    branches (closed form, 1e-12), and the shapes rotate into each other (mass 2 before, mass 1 after, on the lower)."""
    k2_values = np.linspace(90.0, 110.0, 81)
    results = [two_oscillators(k2, coupling=1.0) for k2 in k2_values]
    values = tracked(results)
    lower, upper = coupled_eigenvalues(k2_values, 1.0)
    assert_allclose(values[:, 0], lower, rtol=1e-12)
    assert_allclose(values[:, 1], upper, rtol=1e-12)
    lower_shapes = np.array([result.shapes[:, int(np.argmin(np.abs(result.eigenvalues)))] for result in results])
    assert np.abs(lower_shapes[0, 1]) > 0.9 * np.abs(lower_shapes[0]).max() and np.abs(lower_shapes[-1, 0]) > 0.9 * np.abs(lower_shapes[-1]).max()


def test_veering_jumped_over_is_followed_by_shape():
    """Coupling c = 0.01 and steps of about 5 (the veering is 0.02 wide, between two points): from point to point the
    tracks keep their shapes, as at a crossing: one is mass 1's throughout (within 1e-3 of i sqrt(k1))."""
    k2_values = np.linspace(50.0, 150.0, 20)
    values = tracked([two_oscillators(k2, coupling=0.01) for k2 in k2_values])
    mass_1 = int(np.argmin(np.abs(values[0] - 1j * np.sqrt(K1 + 0.01))))
    assert_allclose(values[:, mass_1], 1j * np.sqrt(K1), rtol=1e-3)
    assert_allclose(values[:, 1 - mass_1], 1j * np.sqrt(k2_values), rtol=1e-3)


def test_a_split_starts_a_track():
    """One coordinate, damping rising through critical (c = 2 sqrt(k) = 20): the oscillatory mode continues as one
    of the two overdamped ones, the other starts a new track; the tracks follow the closed-form branches."""
    dampings = np.linspace(10.0, 30.0, 11)  # 20 is a point: the defective double root, its eigenvalue to sqrt(eps)
    results = [exumodal.solve_modes(exumodal.LinearizedSystem(M=[[1.0]], D=[[c]], K=[[K1]])) for c in dampings]
    values = tracked(results)
    assert values.shape == (11, 2)
    root = np.sqrt(dampings**2 - 4 * K1 + 0j)
    plus, minus = (-dampings + root) / 2, (-dampings - root) / 2
    under, over = dampings < 20.0, dampings > 20.0
    assert_allclose(values[under, 0], plus[under], rtol=1e-12)
    assert np.all(np.isnan(values[under, 1]))
    # behind the split each track stays on one branch
    first, second = (plus, minus) if np.isclose(values[over, 0][0], plus[over][0]) else (minus, plus)
    assert_allclose(values[over, 0], first[over], rtol=1e-12)
    assert_allclose(values[over, 1], second[over], rtol=1e-12)


def synthetic(eigenvalues, shapes, labels=("a", "b", "c", "d")):
    """A ModalResult made directly (no solve): these eigenvalues and shape columns, round-off backward errors."""
    eigenvalues = np.asarray(eigenvalues, dtype=complex)
    return exumodal.ModalResult(
        eigenvalues=eigenvalues,
        shapes=np.asarray(shapes, dtype=complex),
        backward_errors=np.full(len(eigenvalues), 1e-16),
        kinds=("oscillatory",) * len(eigenvalues),
        labels=tuple(labels),
    )


def shape_with_mac(value):
    """[0, x, i y, 1] with x^2 + y^2 = 1 / value - 1: its MAC with e4 is 1 / (1 + x^2 + y^2) = value, with e1 0."""
    spread = np.sqrt(1.0 / value - 1.0)
    return np.array([0.0, 0.6 * spread, 0.8j * spread, 1.0])


@pytest.mark.parametrize(
    "value, followed",
    [(0.45, False), (0.2, False), (0.55, True), (0.9, True)],
    ids=["MAC-0.45-new-track", "MAC-0.2-new-track", "MAC-0.55-followed", "MAC-0.9-followed"],
)
def test_a_match_below_the_least_mac_starts_a_new_track(value, followed):
    """Two modes at 10i and 20i 1/s with shapes e1, e4; at the next point the same eigenvalues, mode 1 the same shape
    and mode 2 a shape whose MAC with e4 is ``value`` (0 with e1). Mode 2's best match is its own track (the
    eigenvalues are equal, the cost is 1 - MAC only), but a pair needs MAC >= 0.5 (tracking.MIN_MAC, documented):
    below it mode 2 starts a track of its own, above it it is followed. Mode 1 is followed either way."""
    e1, e4 = np.eye(4)[0], np.eye(4)[3]
    moved = shape_with_mac(value)
    assert_allclose([hand_mac(e4, moved), hand_mac(e1, moved)], [value, 0.0], atol=1e-15)
    before = synthetic([10j, 20j], np.column_stack([e1, e4]))
    after = synthetic([10j, 20j], np.column_stack([e1, moved]))
    reference, count = follow(None, before, 0)
    assert reference.columns.tolist() == [0, 1] and count == 2
    tracks, count = follow(reference, after, count)
    if followed:
        assert tracks.columns.tolist() == [0, 1] and count == 2
        assert track_modes([before, after]).tolist() == [[0, 1], [0, 1]]
    else:
        assert tracks.columns.tolist() == [0, 2] and count == 3  # a new track, number 2
        assert track_modes([before, after]).tolist() == [[0, 1, -1], [0, -1, 1]]


def test_modes_of_one_shape_are_told_apart_by_their_eigenvalues():
    """An oscillatory mode that splits into two overdamped ones (a 1-DOF system behind critical damping) has one shape:
    the MAC is 1 for every pair, and the relative distance of the eigenvalues in the cost decides. Two modes at
    -1 and -9 1/s, then one at -8.9 1/s (the other left out: n_modes=1 of a sweep): it continues the track at -9,
    not the first one."""
    shape = np.array([[1.0, 0.0, 0.0, 0.0]]).T
    before = synthetic([-1.0, -9.0], np.hstack([shape, shape]))
    after = synthetic([-8.9], shape)
    reference, count = follow(None, before, 0)
    tracks, count = follow(reference, after, count)
    assert tracks.columns.tolist() == [1] and count == 2
    assert track_modes([before, after]).tolist() == [[0, 1], [-1, 0]]


def test_other_coordinates_are_matched_by_eigenvalue():
    """A reference with other coordinates (another mesh): the nearest eigenvalues are the same modes."""
    coarse = exumodal.solve_modes(exumodal.LinearizedSystem(M=np.eye(2), D=np.zeros((2, 2)), K=np.diag([100.0, 400.0])))
    fine = exumodal.solve_modes(exumodal.LinearizedSystem(M=np.eye(3), D=np.zeros((3, 3)), K=np.diag([401.0, 101.0, 900.0])))
    reference, count = follow(None, coarse, 0)
    tracks, count = follow(reference, fine, count)
    # fine's modes by frequency: 101 (track 0), 401 (track 1), 900 (new)
    assert tracks.columns.tolist() == [0, 1, 2] and count == 3


def test_in_track_order_keeps_every_mode():
    """Crossing modes reordered so that mode 1 is mass 1's at every point; no mode is lost."""
    results = [two_oscillators(k2) for k2 in (64.0, 81.0, 121.0, 144.0)]
    ordered = in_track_order(results)
    assert [len(result) for result in ordered] == [2, 2, 2, 2]
    assert_allclose([result.eigenvalues[1] for result in ordered], 10j, rtol=1e-12)
    assert_allclose([result.eigenvalues[0] for result in ordered], 1j * np.sqrt([64.0, 81.0, 121.0, 144.0]), rtol=1e-12)
    for result in ordered:
        assert result.backward_errors.shape == result.eigenvalues.shape == (2,) and result.shapes.shape == (2, 2)


def test_track_modes_skips_missing_points():
    results = [two_oscillators(81.0), None, two_oscillators(121.0)]
    order = track_modes(results)
    assert order[1].tolist() == [-1, -1]
    assert_allclose(results[2].eigenvalues[order[2]], [11j, 10j], rtol=1e-12)  # mass 2's track first, as at 81


def test_track_modes_refuses_other_objects():
    with pytest.raises(exumodal.InputTypeError, match=r"results\[0\] must be a ModalResult"):
        track_modes([np.zeros(2)])


def test_a_repeated_eigenvalue_keeps_the_shapes_from_before():
    """At the crossing the shapes are any basis of the eigenspace (here 45 degrees, as a solver may return them):
    behind it each track is again its own mass's (mass 2's from sqrt(81) to sqrt(121))."""
    crossing = two_oscillators(100.0)
    mixed = dataclasses.replace(crossing, shapes=np.array([[1.0, 1.0], [1.0, -1.0]], dtype=complex) / np.sqrt(2))
    values = tracked([two_oscillators(81.0), mixed, two_oscillators(121.0)])
    assert_allclose(values[:, 0], [9j, 10j, 11j], rtol=1e-12)
    assert_allclose(values[:, 1], [10j, 10j, 10j], rtol=1e-12)


#: a hardening spring k u + K3 u^3 on mass 2: its frozen stiffness 50 + 3 K3 u^2 is 200 N/m at the start (u = 0.1 m)
K3 = 5000.0


def test_modal_at_tracks_modes_that_cross_along_a_transient(mbs):
    """Mass 1 on a linear spring (10 rad/s), mass 2 on a hardening one swinging from u = 0.1 m: its frozen frequency
    sqrt(50 + 3 K3 u^2) passes 10 rad/s twice per swing. simulate(modal_at=...) keeps mode 1 mass 1's at every time
    (10 rad/s to 1e-6) and mode 2 mass 2's, at its frozen frequency from the recorded u (1e-6), though the
    frequency order changes."""
    from exudyn.itemInterface import MarkerNodeCoordinate, Node1D, NodePointGround, ObjectConnectorCoordinateSpringDamper, ObjectMass1D

    ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=mbs.AddNode(NodePointGround()), coordinate=0))
    hardening = lambda mbs, t, item, u, v, k, d, offset: k * u + K3 * u**3  # noqa: E731
    for stiffness, start, force in ((100.0, 0.0, 0), (50.0, 0.1, hardening)):
        node = mbs.AddNode(Node1D(referenceCoordinates=[0.0], initialCoordinates=[start]))
        mbs.AddObject(ObjectMass1D(nodeNumber=node, mass=1.0))
        marker = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=0))
        mbs.AddObject(ObjectConnectorCoordinateSpringDamper(markerNumbers=[ground, marker], stiffness=stiffness, springForceUserFunction=force))
    times = np.arange(0.0, 0.8001, 0.05)
    with pytest.warns(exumodal.NonEquilibriumWarning, match="modal_at: the states at"):
        history = exumodal.simulate(mbs, 0.8, 1e-3, modal_at=times)
    u = np.array([history.coordinates[np.argmin(np.abs(history.time - t)), 1] for t in times])
    frozen = np.sqrt(50.0 + 3 * K3 * u**2)
    assert np.any(frozen < 9.0) and np.any(frozen > 11.0)  # the frequency order changes along the run
    first = np.array([result.eigenvalues[0] for _, result in history.modes])
    second = np.array([result.eigenvalues[1] for _, result in history.modes])
    assert_allclose(first, 10j, rtol=1e-6)
    assert_allclose(second, 1j * frozen, rtol=1e-6)
