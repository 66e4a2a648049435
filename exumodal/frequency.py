"""Frequency response of the closed loop: the steady-state motion under harmonic forces, exact from the linearization.

A force ``b e^{i w t}`` moves the coordinates by ``x e^{i w t}`` with

    P(i w) x = (K + i w D - w^2 M) x = b,

the controller states among the coordinates (their rows are the
controllers' first-order equations), constraints ``G x = 0`` bordered as
``[[P, G^T], [G, 0]] [x; mu] = [b; 0]``. An output ``c`` reads ``c x``
(displacement), ``i w c x`` (velocity) or ``-w^2 c x`` (acceleration).
Dense systems are solved by LAPACK, sparse ones by one SuperLU
factorization per frequency.
"""

import concurrent.futures
import functools
from dataclasses import dataclass

import exudyn as exu
import numpy as np
import scipy.sparse
import scipy.sparse.linalg

from .control import coordinate_weights
from .controllers import LinearController
from .eigen import solve_modes
from .errors import InputTypeError, ModelError, ParameterError
from .linearize import LinearizedSystem, linearize
from .progress import checked_progress, progress_bar, tracked

#: what an output reads, and the power of i w it multiplies the displacement by
QUANTITIES = {"displacement": 0, "velocity": 1, "acceleration": 2}
#: the blocks of frequencies an executor gets (a few per worker, so that the workers stay busy to the end)
_BLOCKS = 8


@dataclass(frozen=True)
class ResonancePeak:
    """A local maximum of one output's response to one input over the frequencies.

    Attributes
    ----------
    frequency_hz : float
        Where the grid has its largest magnitude [Hz] (a grid point).
    magnitude : float
        |value| there.
    output, input : str
        The output's and the input's names.
    mode : int or None
        The number of the mode whose eigenvalue is nearest 2 pi i f (1 = the
        lowest, as in the system's modal table); None for a sparse system,
        whose modes are not all solved, or without ``peak_modes``.
    eigenvalue : complex
        That mode's lambda [1/s]; nan without ``peak_modes``.
    """

    frequency_hz: float
    magnitude: float
    output: str
    input: str
    mode: int | None
    eigenvalue: complex

    @property
    def mode_label(self):
        """The mode as a table shows it: its number, ``"nearest"`` (a sparse system's) or ``"-"`` (none looked up)."""
        return str(self.mode) if self.mode is not None else "-" if np.isnan(self.eigenvalue) else "nearest"

    @property
    def natural_frequency_hz(self):
        """|lambda| / 2 pi of the peak's mode [Hz]."""
        return abs(self.eigenvalue) / (2 * np.pi)

    @property
    def damping_ratio(self):
        """-Re lambda / |lambda| of the peak's mode (0 where lambda = 0)."""
        return -self.eigenvalue.real / abs(self.eigenvalue) if self.eigenvalue else 0.0


@dataclass(frozen=True)
class FrequencyResponse:
    """The response of outputs to unit harmonic forces at inputs.

    Attributes
    ----------
    frequencies_hz : numpy.ndarray
        The frequencies [Hz].
    values : numpy.ndarray of complex
        (n_frequencies x n_outputs x n_inputs): the output per unit input
        force at each frequency (displacement, velocity or acceleration per
        force, in the model's units).
    outputs, inputs : tuple of str
        Their names.
    quantity : str
        What the outputs read: ``"displacement"``, ``"velocity"`` or
        ``"acceleration"``.
    peaks : tuple of ResonancePeak
        The resonance peaks of each output-input pair, by frequency.
    """

    frequencies_hz: np.ndarray
    values: np.ndarray
    outputs: tuple
    inputs: tuple
    quantity: str
    peaks: tuple

    @property
    def magnitude(self):
        """|values|."""
        return np.abs(self.values)

    @property
    def phase_deg(self):
        """The phase of ``values`` [degrees], in (-180, 180]."""
        return np.degrees(np.angle(self.values))

    def table(self):
        """The resonance peaks as text: per output-input pair its peaks with their modes, or where its largest value is.

        Returns
        -------
        str
        """
        hz = self.frequencies_hz
        header = f"{'output <- input':<28}  {'f [Hz]':>10}  {'|value|':>11}  {'dB':>8}  {'mode':>7}  {'f_n [Hz]':>10}  {'zeta':>8}"
        rows = [f"resonance peaks of the {self.quantity} per unit input, {len(hz)} frequencies from {hz.min():.6g} to {hz.max():.6g} Hz",
                header, "-" * len(header)]
        for j, output in enumerate(self.outputs):
            for k, input_ in enumerate(self.inputs):
                pair = f"{output} <- {input_}"
                peaks = [peak for peak in self.peaks if (peak.output, peak.input) == (output, input_)]
                for peak in peaks:
                    rows.append(f"{pair:<28}  {peak.frequency_hz:>10.6g}  {peak.magnitude:>11.5g}  {20 * np.log10(peak.magnitude):>8.2f}  "
                                f"{peak.mode_label:>7}  {peak.natural_frequency_hz:>10.6g}  {peak.damping_ratio:>8.4g}")
                if not peaks:
                    largest = int(np.argmax(self.magnitude[:, j, k]))
                    rows.append(f"{pair:<28}  no peak inside the frequencies; the largest |value| {self.magnitude[largest, j, k]:.5g} "
                                f"is at {hz[largest]:.6g} Hz")
        return "\n".join(rows)


def _signals(lin, owner, role, specs):
    """(n x len(specs)) weights and names of inputs or outputs: a sequence of labels, indices or mappings; for inputs
    also controllers, whose references enter with weights (value, rate): (n x len(specs)) each, rate None for none."""
    if isinstance(specs, (str, dict)) or not isinstance(specs, (list, tuple)) or not specs:
        raise InputTypeError(f"{owner}: {role}s must be a non-empty list of coordinate labels (or {{label: weight}} mappings"
                             f"{', or controllers' if role == 'input' else ''}), got {specs!r}")
    columns = []
    for spec in specs:
        if isinstance(spec, LinearController) and role == "input":
            columns += spec.reference_inputs(lin)
        else:
            row, name = coordinate_weights(lin, owner, role, spec)
            columns.append((name or f"{role}{len(columns)}", row, np.zeros(lin.size)))
    names, values, rates = zip(*columns)
    rates = np.array(rates).T
    return np.array(values).T, (rates if rates.any() else None), tuple(names)


def checked_frequencies(owner, frequencies):
    """The frequencies [Hz] as a 1-D float array (a number is one), or raise naming what they must be."""
    error = ParameterError(f"{owner}: frequencies must be a non-empty 1-D sequence of finite values >= 0 [Hz], got {frequencies!r}")
    try:
        values = np.atleast_1d(np.asarray(frequencies, dtype=float))
    except (TypeError, ValueError):  # text, a mapping
        raise error from None
    if values.ndim != 1 or not len(values) or not np.all(np.isfinite(values)) or np.any(values < 0):
        raise error
    return values


def _singular(owner, omega):
    return ModelError(f"{owner}: P(i w) is singular at {omega / (2 * np.pi):g} Hz (an undamped mode there, or a free body at 0 Hz)")


def harmonic_matrices(lin):
    """(M, D, K, G): what :func:`harmonic_solver` needs of a linearization (a worker gets these, not all of it)."""
    return lin.M, lin.D, lin.K, lin.constraint_jacobian


def _on_pattern(pattern, matrix):
    """The values of ``matrix`` at the nonzeros of ``pattern`` (a superset of its own, both CSC, sorted), 0 elsewhere."""
    def keys(a):  # column-major positions, ascending for sorted CSC
        return np.repeat(np.arange(a.shape[1], dtype=np.int64), np.diff(a.indptr)) * a.shape[0] + a.indices

    matrix.sort_indices()
    values = np.zeros(pattern.nnz, dtype=complex)
    values[np.searchsorted(keys(pattern), keys(matrix))] = matrix.data
    return values


def harmonic_solver(matrices, owner):
    """A function of omega solving P(i omega) X = B (bordered by the constraints) for the coordinates' rows of X.

    ``matrices``: (M, D, K, G) of a linearization (:func:`harmonic_matrices`), dense or sparse."""
    M, D, K, G = matrices
    n = M.shape[0]
    if scipy.sparse.issparse(M):
        # the bordered P(i w) = [[K + i w D - w^2 M, G^T], [G, 0]] on one pattern: per frequency one sum of value vectors
        m = G.shape[0]
        held = scipy.sparse.csc_array((m, m)) if m else None
        parts = [scipy.sparse.block_array([[X, Y], [Z, held]], format="csc") if m else scipy.sparse.csc_array(X)
                 for X, Y, Z in ((K, G.T, G), (D, None, None), (M, None, None))]
        for part in parts:
            part.eliminate_zeros()
        pattern = abs(parts[0]) + abs(parts[1]) + abs(parts[2])  # no cancellation: the union of the nonzeros
        pattern.sort_indices()
        stiffness, damping, mass = (_on_pattern(pattern, part) for part in parts)

        def solve(omega, B):
            P = scipy.sparse.csc_array((stiffness + 1j * omega * damping - omega**2 * mass, pattern.indices, pattern.indptr), shape=pattern.shape)
            try:
                factors = scipy.sparse.linalg.splu(P)
            except RuntimeError as error:  # SuperLU: "Factor is exactly singular"
                raise _singular(owner, omega) from error
            return factors.solve(np.vstack([B, np.zeros((m, B.shape[1]))]).astype(complex))[:n]

        return solve

    def solve(omega, B):
        P = K + 1j * omega * D - omega**2 * M
        bordered = np.block([[P, G.T], [G, np.zeros((G.shape[0], G.shape[0]))]]) if G.shape[0] else P
        rhs = np.vstack([B, np.zeros((G.shape[0], B.shape[1]))])
        try:
            return np.linalg.solve(bordered, rhs)[:n]
        except np.linalg.LinAlgError as error:
            raise _singular(owner, omega) from error

    return solve


def _nearest_mode(lin):
    """A function of f [Hz] giving (number, eigenvalue) of the mode whose eigenvalue is nearest 2 pi i f."""
    if lin.is_sparse:  # its modes are not all solved: one shift-invert run per distinct peak frequency, no number

        @functools.cache
        def nearest(f):
            return None, complex(solve_modes(lin, 1, sigma=2j * np.pi * f, which="nearest").eigenvalues[0])

        return nearest
    eigenvalues = solve_modes(lin).eigenvalues

    def nearest(f):
        number = int(np.argmin(np.abs(eigenvalues - 2j * np.pi * f))) + 1
        return number, complex(eigenvalues[number - 1])

    return nearest


def _peaks(lin, frequencies, values, outputs, inputs, peak_modes):
    """Interior local maxima of each |value| over the frequencies, each with the mode whose eigenvalue is nearest
    2 pi i f (none without ``peak_modes``)."""
    magnitude = np.abs(values)
    found = []
    for j, output in enumerate(outputs):
        for k, input_ in enumerate(inputs):
            m = magnitude[:, j, k]
            found += [(float(frequencies[i]), float(m[i]), output, input_) for i in np.flatnonzero((m[1:-1] > m[:-2]) & (m[1:-1] > m[2:])) + 1]
    nearest = _nearest_mode(lin) if peak_modes and found else lambda f: (None, complex(np.nan, np.nan))
    peaks = [ResonancePeak(f, m, output, input_, *nearest(f)) for f, m, output, input_ in found]
    return tuple(sorted(peaks, key=lambda peak: peak.frequency_hz))


def _responses(matrices, B, B_rate, C, omegas, power, track=iter):
    """(len(omegas) x outputs x inputs): C^T x of P(i w) x = B + i w B_rate at each omega, times (i w)^power;
    ``track(omegas)`` iterates over them (a progress bar)."""
    solve = harmonic_solver(matrices, "frequency_response")
    values = np.empty((len(omegas), C.shape[1], B.shape[1]), dtype=complex)
    for i, omega in enumerate(track(omegas)):
        forces = B if B_rate is None else B + 1j * omega * B_rate
        values[i] = (1j * omega) ** power * (C.T @ solve(omega, forces))
    return values


def _in_parallel(executor, matrices, B, B_rate, C, omegas, power, bar):
    """_responses in blocks of frequencies on the executor's workers, in order; the bar counts finished frequencies."""
    blocks = np.array_split(omegas, min(len(omegas), _BLOCKS))
    futures = {executor.submit(_responses, matrices, B, B_rate, C, block, power): i for i, block in enumerate(blocks)}
    values = [None] * len(blocks)
    for future in concurrent.futures.as_completed(futures):
        values[futures[future]] = future.result()  # a singular P(i w) raises its ModelError here
        if bar is not None:
            bar.update(len(blocks[futures[future]]))
    return np.concatenate(values)


def frequency_response(
    system, inputs, outputs, frequencies, *, at="initial", include_controllers=True, quantity="displacement", peak_modes=True,
    executor=None, progress=None
):
    """The exact frequency response of a linearized system (the closed loop, with its controllers' states).

    Parameters
    ----------
    system : exudyn.MainSystem or LinearizedSystem
        The model, linearized as :func:`exumodal.linearize` does (``at``,
        ``include_controllers``), or a linearization.
    inputs : sequence
        Where unit harmonic forces enter: coordinate labels (``"node1/q0"``,
        a :class:`exumodal.CoordinateLabel`, an index into the
        linearization's coordinates) or mappings ``{label: weight}`` (a joint
        torque between two bodies: ``{child: 1, parent: -1}``); or
        controllers: a unit harmonic reference of each (a PID's x_ref, with
        v_ref its rate; one input per reference of a
        :class:`exumodal.StateSpaceController`, named ``name/r<k>``).
    outputs : sequence
        What is read: labels or mappings as for ``inputs``.
    frequencies : array_like
        The frequencies [Hz], >= 0.
    at, include_controllers
        The operating point and whether the controllers are in, where
        ``system`` is a model; see :func:`exumodal.linearize`.
    quantity : str, optional
        ``"displacement"`` (default), ``"velocity"`` or ``"acceleration"`` of
        the outputs.
    peak_modes : bool, optional
        Name each resonance peak's nearest mode (default True): all modes of
        a dense system, one shift-invert Arnoldi run per distinct peak
        frequency of a sparse one, which can cost more than the response
        itself; False: the peaks alone (their ``mode`` None, ``eigenvalue``
        nan).
    executor : concurrent.futures.Executor, optional
        Where the frequencies are solved: default None, here; an executor
        (a ``concurrent.futures.ProcessPoolExecutor``, a Dask client's
        ``get_executor()``) gets them in blocks, M, D, K and the constraint
        Jacobian pickled with each, and is left running.
    progress : bool or None, optional
        A progress bar on stderr: None (default) on a terminal once the run
        takes 2 s, True always, False never.

    Returns
    -------
    FrequencyResponse

    Raises
    ------
    InputTypeError, ParameterError
        For a system, inputs, outputs, frequencies or quantity that are not
        what is described here, naming the item and what it must be.
    ModelError
        If P(i w) is singular at one of the frequencies: an undamped mode
        exactly there, or a free body (a rigid-body mode) at 0 Hz.
    """
    owner = "frequency_response"
    checked_progress(owner, progress)
    if quantity not in QUANTITIES:
        raise ParameterError(f"{owner}: quantity must be one of {', '.join(map(repr, QUANTITIES))}, got {quantity!r}")
    if not isinstance(peak_modes, bool):
        raise InputTypeError(f"{owner}: peak_modes must be True or False, got {peak_modes!r}")
    if executor is not None and not isinstance(executor, concurrent.futures.Executor):
        raise InputTypeError(f"{owner}: executor must be a concurrent.futures.Executor or None, got {type(executor).__name__}")
    if isinstance(system, exu.MainSystem):
        lin = linearize(system, at=at, include_controllers=include_controllers)
    elif isinstance(system, LinearizedSystem):
        lin = system
    else:
        raise InputTypeError(f"{owner}: system must be an exudyn.MainSystem or a LinearizedSystem, got {type(system).__name__}")
    B, B_rate, input_names = _signals(lin, owner, "input", inputs)
    C, _, output_names = _signals(lin, owner, "output", outputs)
    hz = checked_frequencies(owner, frequencies)
    if executor is None:
        values = _responses(harmonic_matrices(lin), B, B_rate, C, 2 * np.pi * hz, QUANTITIES[quantity], lambda omegas: tracked(owner, progress, omegas, "frequency"))
    else:
        bar = progress_bar(owner, progress, len(hz), "frequency")
        try:
            values = _in_parallel(executor, harmonic_matrices(lin), B, B_rate, C, 2 * np.pi * hz, QUANTITIES[quantity], bar)
        finally:
            if bar is not None:
                bar.close()
    return FrequencyResponse(
        frequencies_hz=hz,
        values=values,
        outputs=output_names,
        inputs=input_names,
        quantity=quantity,
        peaks=_peaks(lin, hz, values, output_names, input_names, peak_modes),
    )
