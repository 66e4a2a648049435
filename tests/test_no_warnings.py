"""exumodal's main job and examples run without warnings from exumodal itself (issue 5).

Warnings raised inside exumodal, or raised by a dependency on exumodal's behalf
(a deprecated Exudyn name used by exumodal is reported at exumodal's line), are
attributed to a file of the package: there must be none.
"""

import warnings
from pathlib import Path

import exumodal
from exumodal import table1

PACKAGE = Path(exumodal.__file__).resolve().parent


def exumodal_warnings(run):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        run()
    return [f"{w.filename}:{w.lineno}: {w.category.__name__}: {w.message}" for w in caught if Path(w.filename).resolve().is_relative_to(PACKAGE)]


def test_table1_without_warnings(tmp_path):
    assert exumodal_warnings(lambda: table1.reproduce(rrd=tmp_path / "table1.rrd")) == []


def test_modal_and_transient_calls_without_warnings(mbs):
    from exumodal.models import chain

    chain.build(mbs, n=4, controllers=[dict(sensor=0, actuator=3, kp=30.0, kd=1.0)])
    # the state half a second into the transient is not an equilibrium: that is said, once, to the caller
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        exumodal.simulate(mbs, 1.0, modal_at=[0.5])
    assert [(w.category, str(w.message)[:62], Path(w.filename).resolve().is_relative_to(PACKAGE)) for w in caught] == [
        (exumodal.NonEquilibriumWarning, "simulate: modal_at: the states at t = 0.5 s are not equilibria", False)
    ]
    assert exumodal_warnings(lambda: exumodal.modal_analysis(mbs, at="static")) == []
