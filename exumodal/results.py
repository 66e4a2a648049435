"""The result of a damped modal analysis: eigenvalues, frequencies, damping ratios, shapes."""

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

#: the kinds of mode, see :class:`ModalResult`
KINDS = ("oscillatory", "overdamped", "rigid", "unstable")


def damping_ratio(eigenvalues):
    """The damping ratio zeta = -Re lambda / |lambda| of each eigenvalue lambda [1/s]: the one definition exumodal uses.

    0 for lambda = 0 (a rigid-body mode, whose ratio is undefined), NaN for NaN
    (a missing mode); never -0.0. An array of the eigenvalues' shape (a scalar's
    is 0-d: ``float()`` it).
    """
    values = np.asarray(eigenvalues, dtype=complex)
    magnitude = np.abs(values)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(magnitude == 0, 0.0, -values.real / magnitude) + 0.0


def log_decrement(eigenvalues):
    """The logarithmic decrement delta = -2 pi Re lambda / |Im lambda| of each eigenvalue lambda [1/s] (rotordynamics'
    measure of damping, API 684: the log of the ratio of successive peaks).

    A real eigenvalue has no period: its decrement is +inf where it decays
    (Re lambda < 0: overdamped), -inf where it grows, 0 for lambda = 0; NaN
    for NaN. An array of the eigenvalues' shape.
    """
    values = np.asarray(eigenvalues, dtype=complex)
    with np.errstate(invalid="ignore", divide="ignore"):
        periodic = -2.0 * np.pi * values.real / np.abs(values.imag)
    real = values.imag == 0
    return np.select([~real, real & (values.real < 0), real & (values.real > 0), real & (values.real == 0)], [periodic, np.inf, -np.inf, 0.0], np.nan) + 0.0


class Frequencies:
    """Frequencies and damping ratios of the modes of a class with an ``eigenvalues`` array (lambda [1/s] per mode)."""

    @property
    def natural_frequencies(self):
        """|lambda| [rad/s] per mode."""
        return np.abs(self.eigenvalues)

    @property
    def natural_frequencies_hz(self):
        """|lambda| / 2 pi [Hz] per mode."""
        return self.natural_frequencies / (2.0 * np.pi)

    @property
    def damped_frequencies(self):
        """|Im lambda| [rad/s] per mode (0 for real eigenvalues)."""
        return np.abs(self.eigenvalues.imag)

    @property
    def damped_frequencies_hz(self):
        """|Im lambda| / 2 pi [Hz] per mode."""
        return self.damped_frequencies / (2.0 * np.pi)

    @property
    def damping_ratios(self):
        """zeta = -Re lambda / |lambda| per mode (:func:`damping_ratio`: 0 for a rigid-body mode's lambda = 0)."""
        return damping_ratio(self.eigenvalues)

    @property
    def log_decrements(self):
        """delta = -2 pi Re lambda / |Im lambda| per mode (:func:`log_decrement`: +inf for a decaying real lambda)."""
        return log_decrement(self.eigenvalues)

    def __len__(self):
        return len(self.eigenvalues)


class Band(NamedTuple):
    """Where a sparse solve found every eigenvalue: the disk |lambda - center| < radius of the complex plane.

    Attributes
    ----------
    center : complex
        The shift sigma [1/s].
    radius : float
        Every eigenvalue with |lambda - center| < radius [1/s] was found.
    count : int
        The eigenvalues found there (each of a conjugate pair, with multiplicity).
    check : str
        How completeness was checked.
    """

    center: complex
    radius: float
    count: int
    check: str

    def __str__(self):
        center = f"{self.center.real:.6g}" if self.center.imag == 0 else f"{self.center:.6g}"
        return f"all {self.count} eigenvalues with |lambda - {center}| < {self.radius:.6g} 1/s found ({self.check})"


@dataclass(frozen=True)
class ModalResult(Frequencies):
    """Modes of (lambda^2 M + lambda D + K) phi = 0, sorted by natural frequency.

    One mode is reported per complex-conjugate pair of eigenvalues (the one
    with positive imaginary part) and one per real eigenvalue; infinite
    eigenvalues (from a singular mass matrix) are never reported.

    Attributes
    ----------
    eigenvalues : numpy.ndarray of complex
        lambda [1/s] per mode.
    shapes : numpy.ndarray of complex
        Mode shapes, one column per mode, in the model's coordinates, scaled
        so that the entry of largest magnitude is 1. Shapes of a repeated
        oscillatory eigenvalue are made orthogonal in M.
    backward_errors : numpy.ndarray
        ||P(lambda) phi|| / ((|lambda|^2 ||M|| + |lambda| ||D|| + ||K||) ||phi||)
        per mode (2-norms): the relative change of M, D, K for which the mode
        is exact. Near 1e-16 is round-off; above 1e-8 (and above the
        linearization's ``uncertainty``, where that is larger) the solve lost
        accuracy, and an AccuracyWarning says so.
    kinds : tuple of str
        Per mode: ``'rigid'`` (lambda = 0 within its error bound: a free body,
        a mechanism), ``'unstable'`` (Re lambda above its error bound: the
        response grows), ``'overdamped'`` (real negative lambda; a critically
        damped coordinate gives a repeated one), ``'oscillatory'`` (complex
        lambda, Re lambda not provably > 0).
    labels : tuple of CoordinateLabel
        The coordinate of each row of ``shapes``.
    condition_numbers : numpy.ndarray
        Per mode, the relative condition number of the computed eigenvalue,
        (|lambda|^2 ||M|| + |lambda| ||D|| + ||K||) ||y|| ||x|| / (|lambda| |y^H P'(lambda) x|)
        from its left and right eigenvectors y, x (Tisseur 2000): how much a
        relative change of M, D, K moves lambda, relatively; infinite for
        lambda = 0 and for a defective eigenvalue.
    error_bounds : numpy.ndarray
        Per mode, the bound [1/s] on the error of the computed eigenvalue
        (before a provably zero one was set to 0): ten times its absolute
        condition number times the largest of its backward error, machine
        epsilon and the linearization's ``uncertainty``; for a (nearly)
        defective eigenvalue, whose first-order bound is unbounded, the
        smaller Hoelder bound from its distance to the nearest other
        eigenvalue (:mod:`exumodal.eigen.pencil`); never below 10 eps
        |lambda|. A mode is rigid when 0 is within it and unstable when
        Re lambda exceeds it.
    is_equilibrium : bool
        Whether the operating point was an equilibrium; if not, the (frozen)
        modes depend on the coordinates of the linearization.
    band : Band or None
        For a sparse solve (some eigenvalues only), the disk of the complex
        plane in which every eigenvalue was found and how that was checked;
        None where all eigenvalues were computed (the dense solver).
    controller_participation : numpy.ndarray or None
        Per mode, the controller states' share of it in [0, 1], from the
        modes' participation factors (:mod:`exumodal.participation`): near 0
        a structural mode, near 1 a mode of the controllers (a slow
        integrator); None without controller states.
    operating_point : OperatingPoint or None
        The Exudyn state the modes are about (the linearization's: what
        :func:`exumodal.log_modes` animates them about); None where the
        linearization did not say (one built by hand).
    solver : str or None
        The solver that found them: ``"dense"``, ``"arnoldi"`` or ``"slepc"``.
    whirl : tuple of str
        Per mode, ``"forward"`` or ``"backward"``: the sense of its lateral
        orbit against the spin of the spinning bodies written in spatial
        increments (:mod:`exumodal.whirl`), ``""`` where nothing spins in
        space, for a real eigenvalue or a linear orbit.
    """

    eigenvalues: np.ndarray
    shapes: np.ndarray
    backward_errors: np.ndarray
    kinds: tuple
    labels: tuple
    condition_numbers: np.ndarray = None
    error_bounds: np.ndarray = None
    is_equilibrium: bool = True
    band: Band = None
    controller_participation: np.ndarray = None
    operating_point: object = None
    solver: str = None
    whirl: tuple = None

    def __post_init__(self):
        for name in ("condition_numbers", "error_bounds"):
            if getattr(self, name) is None:
                object.__setattr__(self, name, np.full(len(self.eigenvalues), np.nan))
        object.__setattr__(self, "whirl", ("",) * len(self.eigenvalues) if self.whirl is None else tuple(self.whirl))

    @property
    def shown_damping_ratios(self):
        """zeta per mode as tables show it: 0 where Re lambda is within its error bound of 0 (its round-off, not a
        damping as far as is known; an unknown bound, NaN, keeps zeta)."""
        zeta = self.damping_ratios
        return np.where(np.abs(zeta) * np.abs(self.eigenvalues) <= self.error_bounds, 0.0, zeta)

    @property
    def is_stable(self):
        """True if no mode grows (no ``'unstable'`` mode); undamped and rigid modes count as stable."""
        return "unstable" not in self.kinds

    def table(self):
        """Return the modes as a text table (one row per mode).

        Columns: mode number, kind, natural frequency f_n and damped frequency
        f_d [Hz], damping ratio zeta (0 where Re lambda is within the error
        bound of 0, not its round-off), Re and Im of lambda, backward error,
        condition number and error bound of lambda, with controller states
        their share of the mode, and where a body spins the logarithmic
        decrement and the whirl; then the verdict on stability and, away from
        an equilibrium, that the modes are frozen.
        """
        shares, decrements = self.controller_participation, self.log_decrements
        rotor = any(self.whirl)
        header = (
            f"{'mode':>4}  {'kind':<11}  {'f_n [Hz]':>12}  {'f_d [Hz]':>12}  {'zeta':>9}  {'Re lambda':>12}  "
            f"{'Im lambda':>12}  {'backward err':>12}  {'condition':>9}  {'error bound':>11}"
            + ("" if shares is None else f"  {'controller':>10}")
            + (f"  {'log dec':>9}  {'whirl':<8}" if rotor else "")
        )
        rows = [header, "-" * len(header)]
        columns = zip(
            self.kinds,
            self.natural_frequencies_hz,
            self.damped_frequencies_hz,
            self.shown_damping_ratios,
            self.eigenvalues,
            self.backward_errors,
            self.condition_numbers,
            self.error_bounds,
        )
        for number, (kind, f_n, f_d, zeta, value, error, condition, bound) in enumerate(columns, start=1):
            rows.append(
                f"{number:>4}  {kind:<11}  {f_n:>12.6g}  {f_d:>12.6g}  {zeta:>9.4g}  "
                f"{value.real:>12.6g}  {value.imag:>12.6g}  {error:>12.2e}  {condition:>9.2g}  {bound:>11.2e}"
                + ("" if shares is None else f"  {shares[number - 1]:>10.1%}")
                + (f"  {decrements[number - 1]:>9.4g}  {self.whirl[number - 1]:<8}" if rotor else "")
            )
        if self.band is not None:
            rows.append(str(self.band))
        if not self.is_equilibrium:
            rows.append("operating point NOT an equilibrium: frozen modes, which depend on the coordinates (see linearize)")
        rows.append("stable" if self.is_stable else "UNSTABLE: at least one mode grows (Re lambda > 0)")
        return "\n".join(rows)
