"""Extract ROSS reference data for the AMB test-rig rotor into ``amb_rotor.npz``.

CI must not depend on ROSS, so this script is run by hand, once, and its output
``tests/data/amb_rotor.npz`` is committed.  It is NOT collected by pytest.

How it was run
--------------
::

    python3 -m venv /tmp/rossvenv && source /tmp/rossvenv/bin/activate
    pip install "ross-rotordynamics==2.3.0" "plotly<6"
    cd /tmp && python /work/main/tests/data/make_amb_rotor.py

with Python 3.11.7, ross-rotordynamics 2.3.0, numpy 2.4.6, scipy 1.17.1,
python-control 0.10.2, plotly 5.24.1 (ROSS needs plotly<6 to import).  The
versions are also stored in the file (``ross_version`` ...).  Run it from a
directory other than the repo: ROSS's CoolProp dependency probes the cwd for
REFPROP.  The script writes only ``amb_rotor.npz`` next to itself.

The model
---------
``ross.rotor_amb_example()``: 52 Timoshenko shaft elements (53 nodes, shear,
rotary inertia and gyroscopic effects on, Rayleigh mass-proportional damping
alpha = 2.5 1/s on the shaft elements only), 19 rigid disks, and two
``MagneticBearingElement`` s, "Magnetic Bearing 0" at node 12 and
"Magnetic Bearing 1" at node 43.  There are no other bearings.

Degrees of freedom: 6 per node, global index = 6*node + local with local
0 = x, 1 = y (lateral translations), 2 = z (axial translation),
3 = alpha (rotation about x), 4 = beta (rotation about y), 5 = theta (torsion
about z).  318 dofs in all.  ``dof_labels`` spells them out ("x_12", ...).

Equation of motion used by ROSS (run_modal, A(speed)):
    M q'' + (C(w) + Omega G) q' + K(w) q = f,
where Omega is the spin speed (rad/s) and the bearing coefficients are
evaluated at w = Omega (``rotor.K(speed)``, ``rotor.C(speed)``; the modal
analysis is thus "synchronous" in the bearing coefficients, NOT evaluated at
the mode's own frequency).  ROSS stores the parts without bearings as
``rotor.M0, K0, C0, G0``; ``K(w) = K0 + sum_b P_b^T K_b(w) P_b`` with the
bearing's 3x3 block on dofs (x, y, z) of its node (same for C, M).  The AMB's
z entries (kzz, czz) are zero, so the AMBs act only on the x and y dofs:

    Magnetic Bearing 0, node 12: x -> dof 72,  y -> dof 73
    Magnetic Bearing 1, node 43: x -> dof 258, y -> dof 259

The mechanical matrices stored here were taken from a second rotor built with
the same shaft and disk elements and an empty bearing list; the script checks
they are identical to the AMB rotor's M0, K0, C0, G0.

How ROSS turns an AMB into k(w), c(w)  (ross/bearing_seal_element.py)
----------------------------------------------------------------------
Electromagnet linearisation (Schweitzer & Maslen, p. 343), mu0 = 4 pi 1e-7,
pole angle alpha_p = 0.392 rad, N = 200 turns, A_g = 1e-4 m^2, g0 = 1e-3 m,
bias current i0 = 1 A:
    ks = -mu0 N^2 A_g i0^2 cos(alpha_p) / g0^3      (= -4645.2686 N/m)
    ki = +mu0 N^2 A_g i0   cos(alpha_p) / g0^2      (=  4.6452686 N/A)
(ROSS writes these as 4 * ... / (4 g0^k); the 4's cancel.)
Controller (no custom transfer function given), a PID whose derivative part
has a first-order low-pass with corner n_f:
    Cc(s) = kp + ki_pid / s + kd s / (1 + s / n_f),
    kp = 1000, ki_pid = 0, kd = 5, n_f = 10000 rad/s.
Equivalent coefficients per controlled axis, from Cc(j w):
    k_eq(w) = ks + ki k_amp k_sense Re Cc(jw)
    c_eq(w) = ki k_amp k_sense Im Cc(jw) / w
with k_amp = k_sense = 1.  In closed form (ki_pid = 0 here):
    Re Cc(jw) = kp + kd (w^2 / n_f) / (1 + (w/n_f)^2)
    Im Cc(jw) = -ki_pid / w + kd w / (1 + (w/n_f)^2)
so k_eq(0) = ks + ki kp = 0 and c_eq(0) = ki kd = 23.226 N s/m.
The isotropic 2x2 [[k_eq,0],[0,k_eq]] is rotated by the sensor-axis angle
(pi/4) to rotor x-y, which leaves it isotropic (cross terms ~1e-13, round-off).

IMPORTANT: ROSS does not use this formula at the evaluation speed directly.
It tabulates k_eq, c_eq on ``frequency = np.logspace(0, 4)`` (50 points,
1 ... 1e4 rad/s) and the bearing's K(w)/C(w) evaluate a
``scipy.interpolate.UnivariateSpline(frequency, table)`` with its defaults
(cubic, smoothing s = len(table) = 50).  The smoothing makes ROSS's values
differ slightly from the exact formula, e.g. at w = 500 rad/s
k: 579.3486 (ROSS) vs 579.2106 (exact), c: 23.16152 vs 23.16842;
at 1200 rad/s k: 3297.736 vs 3297.115, c: 22.87702 vs 22.89663.
Both are stored (``amb_k_ross`` vs ``amb_k_exact`` ...), as are the tables
(``amb_freq_table``, ``amb_k_table``, ``amb_c_table``) so the spline can be
rebuilt with ``UnivariateSpline(amb_freq_table, amb_k_table[b])``.

Sensitivity (run_amb_sensitivity): time-domain, NOT from k_eq/c_eq.  ROSS
removes the AMBs from the rotor, discretises Cc(s) with Tustin at dt, and in
each Newmark step applies F = ki * u + ks * d with u = Cc * (0 - d_meas),
measured in sensor axes v, w rotated by pi/4 from x, y (so the "x"/"y" axes of
the result are really the v/w sensor axes).  A logarithmic chirp
(amplitude 10e-6, 0.001 -> 150 Hz over t_max) is added to the measured signal
of one axis; S = FFT(disturbed) / FFT(chirp) (cross/auto spectrum ratio),
frequencies in Hz with resolution 1/t_max.  NOTE: since ks < 0 and the force
term is "+ ks * d" on the right-hand side, the time-domain model's magnet acts
as a POSITIVE stiffness -ks, i.e. the opposite sign of the frequency-domain
k_eq = ks + ki Re Cc.  With t_max = 1e-2, dt = 1e-4 there are only 100 samples
(50 frequency bins 0, 100, ..., 4900 Hz) and the maximum |S| is at the 0 Hz bin.
So these numbers are only a regression reference for ROSS, not a physical
sensitivity peak.

ROSS's own test (tests/test_rotor_assembly.py::test_run_amb_sensitivity)
asserts max|S| = 0.9915881235 (bearing 0) and 0.9880851953 (bearing 1) for
both axes with speed=0 (not 1200), t_max=1e-2, dt=1e-4,
disturbance_amplitude=10e-6, disturbance_min_frequency=0.001,
disturbance_max_frequency=150; at speed 1200 the same call gives slightly
different values.  Both runs are stored (``senstest_*``: speed 0, ``sens1200_*``).

Arrays in amb_rotor.npz (n = 318 dofs, b = AMB index 0/1, a = axis 0 x / 1 y)
----------------------------------------------------------------------------
M, K_mech, C_mech, G     (n,n)  mass, shaft+disk stiffness, shaft Rayleigh
                                damping, gyroscopic matrix (multiply by Omega),
                                all without bearings.
K_500, C_500             (n,n)  rotor.K(500), rotor.C(500) (with AMBs).
K_1200, C_1200           (n,n)  rotor.K(1200), rotor.C(1200).
dof_labels               (n,)   str, "x_0", "y_0", "z_0", "alpha_0", ...
amb_tags                 (2,)   str, "Magnetic Bearing 0/1".
amb_nodes                (2,)   12, 43.
amb_dofs                 (2,2)  [[72, 73], [258, 259]]: global x, y dofs.
amb_ks, amb_ki, amb_kp, amb_ki_pid, amb_kd, amb_n_f   (2,)  as above.
amb_k_amp, amb_k_sense   (2,2)  per axis gains (all 1).
amb_g0, amb_i0 (2,2), amb_ag, amb_nw, amb_alpha_pole, amb_sensor_angle  (2,)
                                electromagnet data and angles (rad).
amb_freq_table           (50,)  ROSS's tabulation frequencies (rad/s).
amb_k_table, amb_c_table (2,50) ROSS's tabulated kxx = kyy, cxx = cyy.
amb_speeds               (2,)   [500, 1200] rad/s.
amb_k_ross, amb_c_ross   (2,2,2,2) [b, speed, i, j]: ROSS's 2x2 x-y block
                                (spline-evaluated) that K(speed)/C(speed) add.
amb_k_exact, amb_c_exact (2,2)  [b, speed]: the closed-form k_eq, c_eq.
modal_speed              ()     500.
modal_wd, modal_wn, modal_log_dec, modal_damping_ratio  (12,)
                                run_modal(500, num_modes=24) (the 12 lowest
                                modes; num_modes=12, ROSS's default, gives the
                                first 6 of these, identical).
modal_whirl              (12,)  str, "Forward"/"Backward"/"None".
modal_evalues            (12,)  complex eigenvalues of those modes.
A_500_evalues            (636,) complex, all eigenvalues of rotor.A(500)
                                (scipy.linalg.eig), sorted by ROSS's rule
                                (Im>0 first by Im, then Im=0, then Im<0),
                                including the (near) zero rigid-body ones.
modal_evalues_refined    (12,)  complex, the same 12 eigenvalues computed from
                                the STORED M, K_500, C_500 + 500 G: dense eig
                                then Newton refinement on the quadratic problem.
                                Use these as the accurate reference.
modal_evalues_refined_spread (12,) relative change when the refinement is
                                restarted from a perturbed value (~1e-8 for the
                                four heavily damped rigid-ish modes, <3e-12
                                for the others): the attainable accuracy.
sens1200_speed, senstest_speed  ()  1200 and 0.
sens*_t_max, sens*_dt    ()     1e-2, 1e-4.
sens*_max_abs            (2,2)  max |S| [b, a].
sens*_f_at_max           (2,2)  frequency (Hz) of that maximum.
sens*_freq               (50,)  FFT frequencies (Hz).
sens*_S                  (2,2,50) complex S.
ross_version, numpy_version, scipy_version, control_version   str.

Accuracy of ROSS's run_modal numbers
-----------------------------------
run_modal uses ARPACK shift-invert (sigma = 1) on the badly scaled first-order
matrix (axial stiffness ~1e11 N/m against small masses), and its results
change from run to run at the 1e-6 level (mode 5 wd seen as 648.6481,
648.6492, 648.6502 in three runs).  Against ``modal_evalues_refined``
the stored run_modal values differ by up to ~3e-6 relative in wd and up to
~4e-3 relative in log decrement (modes 4-7, 10, 11; the low-damping ones);
the four low modes agree to ~5e-7.  Compare to ROSS with such tolerances,
or to the refined values tightly.

Free directions
---------------
The AMBs have kzz = czz = 0 and nothing restrains torsion, so with the AMBs
the rotor is free axially (all z equal) and torsionally (all theta equal):
K_500 times these shapes is 0 (and they are exact null vectors of K_mech,
which additionally has x, y translation and the two tilts, x = z_pos with
beta = 1 and y = z_pos with alpha = -1, as null vectors: 6 in all).  In
A(500) these give two eigenvalues ~0 (|lambda| < 1e-4, numerically) plus two
real ones -1.412 and -0.306 1/s from the shaft's mass-proportional damping
(alpha = 2.5 1/s times the shaft's share of total mass / polar inertia).  ROSS
drops only |lambda| <= 0.1.  Modes 8 and 9 (3586.3, 4069.3 rad/s, whirl
"None") are purely torsional (theta); there are no axial modes below 5000.

Sanity checks are printed at the end (eigenvalues of the stored first-order
system vs run_modal; reassembly of K(500), C(500) from K_mech, C_mech and the
AMB blocks; zero-frequency (rigid) modes).
"""

import os
import warnings

import numpy as np
import scipy
import scipy.linalg as sla

warnings.filterwarnings("ignore")

import control  # noqa: E402
import ross as rs  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "amb_rotor.npz")
SPEEDS = (500.0, 1200.0)
LOCAL = ("x", "y", "z", "alpha", "beta", "theta")


def exact_coefficients(b, w):
    """Closed-form k_eq(w), c_eq(w) of one AMB axis (see module docstring)."""
    gain = b.ki * np.ravel(b.k_amp)[0] * np.ravel(b.k_sense)[0]
    den = 1.0 + (w / b.n_f) ** 2
    re = b.kp_pid + b.kd_pid * (w**2 / b.n_f) / den
    im = -b.ki_pid / w + b.kd_pid * w / den
    return b.ks + gain * re, gain * im / w


def first_order_evalues(M, K, D):
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(M, K), -np.linalg.solve(M, D)]])
    return sla.eigvals(A)


def refine_quadratic(M, K, D, lam, x, iters=30):
    """Newton (nonlinear inverse) iteration on (lam^2 M + lam D + K) x = 0."""
    x = x / np.linalg.norm(x)
    for _ in range(iters):
        z = np.linalg.solve(lam**2 * M + lam * D + K, (2 * lam * M + D) @ x)
        new = lam - 1.0 / np.vdot(x, z)
        x = z / np.linalg.norm(z)
        done = abs(new - lam) <= 1e-15 * abs(lam)
        lam = new
        if done:
            break
    return lam


def accurate_modes(M, K, D, nmodes):
    """Lowest nmodes eigenvalues (Im > 0) of the quadratic problem, dense
    eig of the first-order matrix followed by Newton refinement, plus a
    spread estimate (difference after restarting from a perturbed value)."""
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(M, K), -np.linalg.solve(M, D)]])
    w, V = sla.eig(A)
    keep = (np.abs(w) > 1e-1) & (w.imag > 0)
    w, V = w[keep], V[:n, keep]
    order = np.argsort(w.imag)[:nmodes]
    lam = np.array([refine_quadratic(M, K, D, w[k], V[:, k]) for k in order])
    lam2 = np.array([refine_quadratic(M, K, D, value * (1 + 1e-5), V[:, k])
                     for value, k in zip(lam, order)])
    return lam, np.abs(lam2 - lam) / np.abs(lam)


def ross_sort(ev):
    evt = np.around(ev, decimals=10)
    sign = np.where(evt.imag == 0, 1, np.where(evt.imag < 0, 2, 0))
    return ev[np.lexsort((np.abs(evt), evt.imag, sign))]


def sensitivity(rotor, speed, ambs, **kw):
    res = rotor.run_amb_sensitivity(speed=speed, t_max=1e-2, dt=1e-4,
                                    verbose=0, **kw)
    f = np.asarray(res.sensitivities_frequencies, dtype=float)
    mx = np.zeros((len(ambs), 2))
    fm = np.zeros((len(ambs), 2))
    S = np.zeros((len(ambs), 2, len(f)), dtype=complex)
    for i, b in enumerate(ambs):
        for a, ax in enumerate("xy"):
            mx[i, a] = res.max_abs_sensitivities[b.tag][ax]
            absS = np.asarray(res.sensitivities_abs[b.tag][ax])
            fm[i, a] = f[np.argmax(absS)]
            S[i, a] = np.asarray(res.sensitivities[b.tag][ax])
            assert res.sensitivity_compute_dofs[b.tag][ax] == 6 * b.n + a
    return dict(speed=float(speed), t_max=1e-2, dt=1e-4, max_abs=mx,
                f_at_max=fm, freq=f, S=S)


def main():
    rotor = rs.rotor_amb_example()
    assert rotor.number_dof == 6 and rotor.ndof == 318
    ambs = [b for b in rotor.bearing_elements
            if isinstance(b, rs.MagneticBearingElement)]
    assert len(ambs) == len(rotor.bearing_elements) == 2
    ndof = rotor.ndof

    # --- mechanical matrices: same shaft + disks, no bearings -------------
    mech = rs.Rotor(rotor.shaft_elements, rotor.disk_elements, [])
    M = mech.M(0)
    K_mech = mech.K(0)
    C_mech = mech.C(0)
    G = mech.G()
    for name, X in (("M0", M), ("K0", K_mech), ("C0", C_mech), ("G0", G)):
        assert np.array_equal(getattr(rotor, name), X), name
    assert np.array_equal(rotor.M(500), M)

    dof_labels = np.array([f"{LOCAL[i % 6]}_{i // 6}" for i in range(ndof)])

    # --- AMB data ---------------------------------------------------------
    amb_dofs = np.array([[6 * b.n, 6 * b.n + 1] for b in ambs])
    for b, d in zip(ambs, amb_dofs):
        gi = b.dof_global_index
        assert [gi[f"x_{b.n}"], gi[f"y_{b.n}"], gi[f"z_{b.n}"]] == [d[0], d[1], d[0] + 2]
    k_ross = np.zeros((2, len(SPEEDS), 2, 2))
    c_ross = np.zeros_like(k_ross)
    k_exact = np.zeros((2, len(SPEEDS)))
    c_exact = np.zeros_like(k_exact)
    for i, b in enumerate(ambs):
        for j, w in enumerate(SPEEDS):
            Kb, Cb = b.K(w), b.C(w)
            assert Kb[2, 2] == 0 and Cb[2, 2] == 0
            k_ross[i, j], c_ross[i, j] = Kb[:2, :2], Cb[:2, :2]
            k_exact[i, j], c_exact[i, j] = exact_coefficients(b, w)
        # tabulated values equal the closed form on ROSS's grid
        ke, ce = exact_coefficients(b, np.asarray(b.frequency))
        assert np.allclose(b.kxx, ke, rtol=1e-10, atol=1e-8)
        assert np.allclose(b.cxx, ce, rtol=1e-10, atol=1e-10)

    full = {}
    for w in SPEEDS:
        full[f"K_{int(w)}"] = rotor.K(w)
        full[f"C_{int(w)}"] = rotor.C(w)

    # --- modal analysis at 500 rad/s --------------------------------------
    m6 = rotor.run_modal(500)
    modal = rotor.run_modal(500, num_modes=24)
    assert np.allclose(m6.wd, modal.wd[:6], rtol=1e-9)
    nm = len(modal.wd)
    modal_whirl = np.array([str(s) for s in modal.whirl_direction()])
    A_ev = ross_sort(sla.eigvals(rotor.A(500)))
    lam_ref, lam_spread = accurate_modes(M, full["K_500"],
                                         full["C_500"] + 500 * G, nm)

    # --- sensitivities ----------------------------------------------------
    s1200 = sensitivity(rs.rotor_amb_example(), 1200, ambs)
    stest = sensitivity(rs.rotor_amb_example(), 0, ambs,
                        disturbance_amplitude=10e-6,
                        disturbance_min_frequency=0.001,
                        disturbance_max_frequency=150)

    data = dict(
        M=M, K_mech=K_mech, C_mech=C_mech, G=G, **full,
        dof_labels=dof_labels,
        amb_tags=np.array([b.tag for b in ambs]),
        amb_nodes=np.array([b.n for b in ambs]),
        amb_dofs=amb_dofs,
        amb_ks=np.array([b.ks for b in ambs]),
        amb_ki=np.array([b.ki for b in ambs]),
        amb_kp=np.array([float(b.kp_pid) for b in ambs]),
        amb_ki_pid=np.array([float(b.ki_pid) for b in ambs]),
        amb_kd=np.array([float(b.kd_pid) for b in ambs]),
        amb_n_f=np.array([float(b.n_f) for b in ambs]),
        amb_k_amp=np.array([np.broadcast_to(b.k_amp, 2) for b in ambs], float),
        amb_k_sense=np.array([np.broadcast_to(b.k_sense, 2) for b in ambs], float),
        amb_g0=np.array([b.g0 for b in ambs]),
        amb_i0=np.array([np.broadcast_to(b.i0, 2) for b in ambs], float),
        amb_ag=np.array([b.ag for b in ambs]),
        amb_nw=np.array([float(b.nw) for b in ambs]),
        amb_alpha_pole=np.array([b.alpha for b in ambs]),
        amb_sensor_angle=np.array([b.sensors_axis_rotation for b in ambs]),
        amb_freq_table=np.asarray(ambs[0].frequency, float),
        amb_k_table=np.array([b.kxx for b in ambs], float),
        amb_c_table=np.array([b.cxx for b in ambs], float),
        amb_speeds=np.array(SPEEDS),
        amb_k_ross=k_ross, amb_c_ross=c_ross,
        amb_k_exact=k_exact, amb_c_exact=c_exact,
        modal_speed=np.float64(500.0),
        modal_wd=np.asarray(modal.wd), modal_wn=np.asarray(modal.wn),
        modal_log_dec=np.asarray(modal.log_dec),
        modal_damping_ratio=np.asarray(modal.damping_ratio),
        modal_whirl=modal_whirl,
        modal_evalues=np.asarray(modal.evalues[:nm]),
        A_500_evalues=A_ev,
        modal_evalues_refined=lam_ref,
        modal_evalues_refined_spread=lam_spread,
        ross_version=np.array(rs.__version__),
        numpy_version=np.array(np.__version__),
        scipy_version=np.array(scipy.__version__),
        control_version=np.array(control.__version__),
    )
    for prefix, s in (("sens1200_", s1200), ("senstest_", stest)):
        for k, v in s.items():
            data[prefix + k] = np.asarray(v)
    np.savez_compressed(OUT, **data)
    print(f"wrote {OUT} ({os.path.getsize(OUT) / 1e6:.2f} MB)")

    # --- sanity checks ----------------------------------------------------
    print("\n(a) first-order eigenvalues from stored M, K_500, C_500 + 500 G")
    ev = first_order_evalues(M, full["K_500"], full["C_500"] + 500 * G)
    ev = ev[(np.abs(ev) > 1e-1) & (ev.imag > 0)]
    ev = ev[np.argsort(ev.imag)][:nm]
    zeta = -ev.real / np.abs(ev)
    logdec = 2 * np.pi * zeta / np.sqrt(1 - zeta**2)
    print("  max rel err wd     :", np.max(np.abs(ev.imag / modal.wd - 1)))
    print("  max abs err log_dec:", np.max(np.abs(logdec - modal.log_dec)))
    print("  max rel err vs A_500_evalues:",
          np.max(np.abs(ev / A_ev[:nm] - 1)))
    zr = -lam_ref.real / np.abs(lam_ref)
    ldr = 2 * np.pi * zr / np.sqrt(1 - zr**2)
    print("  refined vs run_modal: rel err wd per mode",
          np.array2string(np.abs(lam_ref.imag / modal.wd - 1), precision=1))
    print("  refined vs run_modal: rel err log_dec per mode",
          np.array2string(np.abs(ldr / modal.log_dec - 1), precision=1))
    print("  refined vs dense eig: max rel err", np.max(np.abs(lam_ref / ev - 1)),
          "; refinement spread", np.array2string(lam_spread, precision=1))

    print("\n(b) reassembly K_mech/C_mech + AMB blocks vs ROSS K(w), C(w)")
    for j, w in enumerate(SPEEDS):
        Kr, Cr = K_mech.copy(), C_mech.copy()
        Ke, Ce = K_mech.copy(), C_mech.copy()
        for i, d in enumerate(amb_dofs):
            Kr[np.ix_(d, d)] += k_ross[i, j]
            Cr[np.ix_(d, d)] += c_ross[i, j]
            Ke[np.ix_(d, d)] += k_exact[i, j] * np.eye(2)
            Ce[np.ix_(d, d)] += c_exact[i, j] * np.eye(2)
        Kw, Cw = full[f"K_{int(w)}"], full[f"C_{int(w)}"]
        dK = Kw - K_mech
        mask = np.zeros_like(dK, bool)
        for d in amb_dofs:
            mask[np.ix_(d, d)] = True
        print(f"  w={w:6.0f}: |K(w)-K_mech| outside AMB dofs = {np.abs(dK[~mask]).max():.1e},"
              f" |C(w)-C_mech| outside = {np.abs((Cw - C_mech)[~mask]).max():.1e}")
        print(f"           ROSS blocks: max|dK| = {np.abs(Kr - Kw).max():.1e},"
              f" max|dC| = {np.abs(Cr - Cw).max():.1e}")
        print(f"           k ROSS {k_ross[0, j, 0, 0]:.6f} exact {k_exact[0, j]:.6f}"
              f" (diff {k_ross[0, j, 0, 0] - k_exact[0, j]:+.3e});"
              f" c ROSS {c_ross[0, j, 0, 0]:.6f} exact {c_exact[0, j]:.6f}"
              f" (diff {c_ross[0, j, 0, 0] - c_exact[0, j]:+.3e});"
              f" cross k {np.abs(k_ross[:, j, 0, 1]).max():.1e}")

    print("\n(c) rigid-body (zero-frequency) modes")
    zpos = np.asarray(rotor.nodes_pos)
    rigid = {}
    for name, loc in (("x", 0), ("y", 1), ("z", 2), ("theta", 5)):
        e = np.zeros(ndof)
        e[loc::6] = 1.0
        rigid[name] = e
    e = np.zeros(ndof)          # tilt in x-z plane: x = s * z_pos, beta = s
    e[0::6], e[4::6] = zpos, 1.0
    rigid["tilt_xz(x=z,beta=1)"] = e
    e = np.zeros(ndof)          # tilt in y-z plane: y = z_pos, alpha = -1
    e[1::6], e[3::6] = zpos, -1.0
    rigid["tilt_yz(y=z,alpha=-1)"] = e
    for name, K in (("K_mech", K_mech), ("K_500", full["K_500"])):
        nK = np.linalg.norm(K, 2)
        txt = ", ".join(f"{k}: {np.linalg.norm(K @ v) / (nK * np.linalg.norm(v)):.1e}"
                        for k, v in rigid.items())
        lam = sla.eigh(0.5 * (K + K.T), M, eigvals_only=True)
        print(f"  {name}: ||K e||/(||K|| ||e||) for rigid shapes: {txt}")
        print(f"    lowest omega^2 of (K, M): {np.array2string(lam[:8], precision=3)}")
    nz = np.sum(np.abs(A_ev) <= 1e-1)
    print(f"  A(500): {nz} eigenvalues with |lambda| <= 0.1 (ROSS filters these):",
          np.array2string(A_ev[np.abs(A_ev) <= 1e-1], precision=3))

    print("\nrun_modal(500):")
    print("  mode  wd [rad/s]     wn [rad/s]    log_dec    zeta      whirl")
    for k in range(nm):
        print(f"  {k:3d} {modal.wd[k]:12.4f} {modal.wn[k]:12.4f} {modal.log_dec[k]:10.5f}"
              f" {modal.damping_ratio[k]:9.5f}  {modal_whirl[k]}")
    for prefix, s in (("sens1200", s1200), ("senstest", stest)):
        print(f"\n{prefix} (speed {s['speed']}): max|S| [b, axis] =\n{s['max_abs']!r}"
              f"\n  at f [Hz] = {s['f_at_max'].tolist()}")


if __name__ == "__main__":
    main()
