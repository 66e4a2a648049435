"""How often exumodal.verify fails where the modal prediction is right: its false-failure rate over a set of runs.

Every model here has a right prediction (its closed form or its own tests say so), so a run where verify does not
agree is a false failure. The runs vary what a user varies: the motion's amplitude, the window (t_end, t_start),
the step and, for the beam, the integrator's spectral radius. Run it once per BLAS setting, e.g.
``OPENBLAS_NUM_THREADS=1 python benchmarks/verify_false_failures.py`` and without the variable; it prints one line
per model family (runs, false failures) and each failing run's settings and rows. About three minutes.

- the hinged box of models/hinged_box.py (Euler parameters, Rxyz, rotation vector), released at 0.005 or 0.02 rad;
- the cart-pendulum of models/cart_pendulum.py, the cart pushed at 1e-4 to 1e-2 m/s;
- the radar's meshed mast (models/radar.py, 2 elements), both references stepped by 1e-6 or 1e-5 rad;
- Table 1's six scenarios (models/one_dof.py), F = 10 N;
- the loaded ANCF cantilever of tests/test_static_search.py (8 elements, 0.1 N at its tip, full Newton on increments)
  with numerical damping of the modes its step does not resolve.
"""

import itertools
import os
import sys
import warnings
from pathlib import Path

import exudyn as exu

import exumodal
from exumodal.models import cart_pendulum, hinged_box, one_dof, radar

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))  # the cantilever of the static-search tests
from test_static_search import CANTILEVER, cantilever  # noqa: E402


def _box(node_type, angle):
    return lambda mbs: hinged_box.build(mbs, node_type=node_type, angle=angle)


def _cart(push):
    return lambda mbs: cart_pendulum.build(mbs, push=push)


def _mast(step):
    pointing = (0.3, 0.6)
    return lambda mbs: radar.build(mbs, azimuth=pointing[0], elevation=pointing[1], azimuth_reference=pointing[0] + step, elevation_reference=pointing[1] + step, mast_elements=2)


def _scenario(scenario):
    return lambda mbs: one_dof.build(mbs, **scenario.parameters())


def _beam_settings():
    settings = exu.SimulationSettings()
    settings.timeIntegration.newton.useModifiedNewton = False  # on increments, full Newton (README)
    settings.timeIntegration.newton.residualMode = 1
    return settings


def runs():
    """(family, description, builder, verify keyword arguments) of every run."""
    for node_type, angle, t_end, step in itertools.product(hinged_box.NODE_TYPES, (0.005, 0.02), (3.0, 6.0), (5e-4, 1e-3)):
        yield "hinged box", f"{node_type} angle={angle} t_end={t_end} step={step}", _box(node_type, angle), dict(t_end=t_end, step=step)
    for push, t_end, step in itertools.product((1e-4, 1e-3, 1e-2), (5.0, 10.0), (5e-4, 1e-3)):
        yield "cart-pendulum", f"push={push} t_end={t_end} step={step}", _cart(push), dict(t_end=t_end, step=step)
    for reference_step, t_end, step in itertools.product((1e-6, 1e-5), (2.0, 5.0), (1e-4, 2.5e-4)):
        yield "meshed mast", f"reference step={reference_step} t_end={t_end} step={step}", _mast(reference_step), dict(t_end=t_end, step=step, at="static")
    for scenario, t_end, step in itertools.product(one_dof.TABLE1, (5.0, 10.0), (one_dof.PAPER_STEP, 1e-3)):
        yield "Table 1", f"{scenario.name} t_end={t_end} step={step}", _scenario(scenario), dict(t_end=t_end, step=step)
    for radius, t_start, t_end in itertools.product((0.8, 0.9), (None, 0.2), (2.0, 3.0)):
        yield (
            "loaded cantilever",
            f"spectral_radius={radius} t_start={t_start} t_end={t_end}",
            lambda mbs: cantilever(mbs, **CANTILEVER),
            dict(t_end=t_end, step=1e-4, t_start=t_start, spectral_radius=radius, settings=_beam_settings()),
        )


def main():
    threads = os.environ.get("OPENBLAS_NUM_THREADS", "default")
    print(f"verify's false failures (OPENBLAS_NUM_THREADS={threads})")
    totals, failures = {}, {}
    for family, description, build, arguments in runs():
        mbs = exu.SystemContainer().AddSystem()
        build(mbs)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the runs' warnings (dropped initial velocities, accuracy) are not verdicts
            arguments = dict(arguments)
            result = exumodal.verify(mbs, arguments.pop("t_end"), arguments.pop("step"), **arguments)
        totals[family] = totals.get(family, 0) + 1
        if not result.agrees:
            rows = "; ".join(f"{c.mode or '-'}: {c.verdict}" for c in result.comparisons if c.is_failure)
            failures.setdefault(family, []).append(f"{description}: {rows}")
    for family, count in totals.items():
        failed = failures.get(family, [])
        print(f"{family:>18}: {len(failed)} of {count} runs fail")
        for line in failed:
            print(f"{'':>20}{line}")
    print(f"{'all':>18}: {sum(map(len, failures.values()))} of {sum(totals.values())} runs fail")


main()
