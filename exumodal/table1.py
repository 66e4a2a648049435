"""The reference's Table 1, reproduced five ways per scenario.

(a) the closed form of the reference, Eq. (26)-(28); (b) exumodal's modal
solve of the Exudyn model, controller included; (c) the classical analysis of
the same model, mechanics only; (d) the value the paper prints; (e) the
transient of the same model (F = 10 N from rest, step 0.0005 s, as in the
paper's FEDEM runs): the period from the velocity's zero crossings and the
damping ratio identified from the response.
"""

import math

import exudyn as exu

from .rerun import open_file
from .eigen import modal_analysis
from .models import one_dof
from .results import damping_ratio
from .verify import verify

#: (a) and (b) must agree this closely (frequency relative, damping ratio absolute)
TOLERANCE = 1e-9
#: (e) and (b) must agree this closely (frequency relative: the trapezoidal rule's period error is
#: (omega h)^2 / 12 <= 3e-6 here; damping ratio absolute)
TRANSIENT_TOLERANCE = 1e-5
ZETA_TRANSIENT_TOLERANCE = 1e-3
#: duration of each transient [s]: 5 to 9 periods, long enough for zeta = 0.5 to decay to round-off
TRANSIENT_DURATION = 5.0


def closed_form(m, k, kp, c, kd):
    """Damped eigenfrequency and damping ratio of the coupled 1-DOF system, Eq. (26)-(28).

    Parameters
    ----------
    m, k, kp, c, kd : float
        Mass, spring stiffness, proportional gain, damping, derivative gain (SI).

    Returns
    -------
    f_hz : float
        omega_e sqrt(1 - zeta^2) / 2 pi [Hz], with omega_e = sqrt((k + kp) / m).
    zeta : float
        (c + kd) / (2 sqrt((k + kp) m)).
    """
    omega = math.sqrt((k + kp) / m)
    zeta = (c + kd) / (2.0 * math.sqrt((k + kp) * m))
    return omega * math.sqrt(1.0 - zeta**2) / (2.0 * math.pi), zeta


def entity(scenario):
    """Rerun entity path of a scenario's transient."""
    return f"one_dof/{scenario.name}"


def reproduce(scenarios=one_dof.TABLE1, rrd=None, *, overwrite=False):
    """Compute the rows of Table 1.

    Parameters
    ----------
    scenarios : sequence of one_dof.Scenario, optional
        Default: the six scenarios I-VI of the reference.
    rrd : str or os.PathLike, optional
        Write all transients into this Rerun file, one entity per scenario.
    overwrite : bool, optional
        Replace ``rrd`` where it is a file other than a Rerun file; default
        False: refused with an :class:`~exumodal.OutputPathError`.

    Returns
    -------
    list of dict
        Per scenario: ``scenario, k, kp, c, kd, zeta`` (closed form),
        ``f_formula_hz``, ``f_modal_hz``, ``zeta_modal``, ``f_classical_hz``,
        ``period_transient_s``, ``f_transient_hz``, ``zeta_transient``,
        ``zeta_paper``, ``f_paper_hz``, ``period_paper_s``, and ``agree``:
        (a) equals (b) within :data:`TOLERANCE` and (e) equals (b) within
        :data:`TRANSIENT_TOLERANCE` (frequency) and
        :data:`ZETA_TRANSIENT_TOLERANCE` (damping ratio).
    """
    stream = None
    if rrd is not None:
        stream = open_file(rrd, overwrite=overwrite, owner="reproduce")  # each run adds its tab to the file's default blueprint
    try:
        return [_row(scenario, stream) for scenario in scenarios]
    finally:
        if stream is not None:
            stream.disconnect()


def _row(scenario, stream):
    f_formula, zeta = closed_form(one_dof.PAPER_PARAMETERS["m"], scenario.k, scenario.kp, scenario.c, scenario.kd)
    container = exu.SystemContainer()
    mbs = container.AddSystem()
    one_dof.build(mbs, **scenario.parameters())
    # about the static equilibrium under F, around which the transient oscillates
    classical = modal_analysis(mbs, include_controllers=False, at="static")
    run = verify(mbs, TRANSIENT_DURATION, one_dof.PAPER_STEP, recording=stream, entity=entity(scenario), at="static")
    modal, transient = run.modal, run.comparisons[0].identified
    f_modal, zeta_modal = float(modal.damped_frequencies_hz[0]), float(modal.damping_ratios[0])
    f_transient = 1.0 / run.period
    zeta_transient = float(damping_ratio(transient))
    return dict(
        scenario=scenario.name,
        k=scenario.k,
        kp=scenario.kp,
        c=scenario.c,
        kd=scenario.kd,
        zeta=zeta,
        f_formula_hz=f_formula,
        f_modal_hz=f_modal,
        zeta_modal=zeta_modal,
        f_classical_hz=float(classical.damped_frequencies_hz[0]),
        period_transient_s=run.period,
        f_transient_hz=f_transient,
        zeta_transient=zeta_transient,
        zeta_paper=scenario.zeta_paper,
        f_paper_hz=scenario.f_paper_hz,
        period_paper_s=scenario.period_paper_s,
        agree=(
            abs(f_modal - f_formula) <= TOLERANCE * f_formula
            and abs(zeta_modal - zeta) <= TOLERANCE
            and abs(f_transient - f_modal) <= TRANSIENT_TOLERANCE * f_modal
            and abs(zeta_transient - zeta_modal) <= ZETA_TRANSIENT_TOLERANCE
        ),
    )


_MODAL_COLUMNS = (
    ("scenario", "scen", "{}"),
    ("k", "k [N/m]", "{:g}"),
    ("kp", "Kp [N/m]", "{:g}"),
    ("c", "c [Ns/m]", "{:g}"),
    ("kd", "Kd [Ns/m]", "{:g}"),
    ("zeta", "zeta", "{:.6f}"),
    ("f_formula_hz", "(a) formula [Hz]", "{:.9f}"),
    ("f_modal_hz", "(b) modal [Hz]", "{:.9f}"),
    ("zeta_modal", "(b) zeta", "{:.9f}"),
    ("f_classical_hz", "(c) classical [Hz]", "{:.6f}"),
    ("f_paper_hz", "(d) paper [Hz]", "{:.2f}"),
)
_TRANSIENT_COLUMNS = (
    ("scenario", "scen", "{}"),
    ("period_transient_s", "(e) period [s]", "{:.7f}"),
    ("f_transient_hz", "(e) f [Hz]", "{:.7f}"),
    ("zeta_transient", "(e) zeta", "{:.6f}"),
    ("period_paper_s", "FEDEM period [s]", "{:.4f}"),
)


def _cell(form, value):
    """``value`` in ``form``, without the sign of a value that rounds to zero (``-0.000000``)."""
    text = form.format(value)
    return text[1:] if text.startswith("-") and not text.strip("-0.") else text


def _table(rows, columns):
    cells = [[title for _, title, _ in columns]]
    cells += [[_cell(form, row[key]) for key, _, form in columns] for row in rows]
    widths = [max(len(line[i]) for line in cells) for i in range(len(columns))]
    lines = ["  ".join(cell.rjust(width) for cell, width in zip(line, widths)) for line in cells]
    lines.insert(1, "-" * len(lines[0]))
    return "\n".join(lines)


def format_rows(rows):
    """Return Table 1 rows (from :func:`reproduce`) as text: the modal columns, then the transient's."""
    return _table(rows, _MODAL_COLUMNS) + "\n\n" + _table(rows, _TRANSIENT_COLUMNS)
