"""The Python API never destroys a user's file (issue 22, item 2): every rrd= refuses a file that is not a Rerun file.

The command line refused such a file (without --force) while exumodal.simulate(mbs, 0.1, rrd="victim.py") replaced a
model script with Rerun bytes, and verify and log_modes likewise. Now simulate, verify, log_modes, log_sweep and
table1.reproduce raise OutputPathError naming the file and leave it as it was; overwrite=True replaces it; a Rerun
file (or an empty file) is replaced as before.
"""

import pytest

import exumodal
from exumodal import table1
from exumodal.executors import SerialExecutor
from exumodal.models import one_dof
from exumodal.rerun import log_sweep
from exumodal.rerun.streams import RRD_MAGIC

SCRIPT = "def build(mbs):\n    pass  # a user's model script\n"


def _one_dof(mbs, kp):
    one_dof.build(mbs, k=100.0, kp=kp)


def _writers(mbs):
    """Each API that writes a Rerun file, as a function of (path, overwrite)."""
    one_dof.build(mbs, k=100.0, force=10.0)  # pushed from rest: at="static" is its equilibrium
    mbs.Assemble()
    modes = exumodal.modal_analysis(mbs, at="static")
    points = exumodal.sweep(_one_dof, {"kp": [1.0, 2.0]}, at="static", executor=SerialExecutor())
    return {
        "simulate": lambda path, overwrite: exumodal.simulate(mbs, 0.01, rrd=path, overwrite=overwrite),
        "verify": lambda path, overwrite: exumodal.verify(mbs, 1.0, rrd=path, overwrite=overwrite),
        "log_modes": lambda path, overwrite: exumodal.log_modes(modes, mbs, path, overwrite=overwrite),
        "log_sweep": lambda path, overwrite: log_sweep(points, path, overwrite=overwrite),
        "reproduce": lambda path, overwrite: table1.reproduce(one_dof.TABLE1[:1], rrd=path, overwrite=overwrite),
    }


@pytest.mark.parametrize("writer", ["simulate", "verify", "log_modes", "log_sweep", "reproduce"])
def test_a_file_that_is_not_a_rerun_file_is_not_replaced(mbs, tmp_path, writer):
    write = _writers(mbs)[writer]
    victim = tmp_path / "victim.py"
    victim.write_text(SCRIPT)
    with pytest.raises(exumodal.OutputPathError, match=rf"{writer}: '.*victim.py' exists and is not a Rerun file: not replaced \(overwrite=True replaces it\)"):
        write(victim, False)
    assert victim.read_text() == SCRIPT
    write(victim, True)  # asked for
    assert victim.read_bytes()[:4] in RRD_MAGIC


@pytest.mark.parametrize("writer", ["simulate", "log_modes"])
def test_a_rerun_file_and_an_empty_file_are_replaced(mbs, tmp_path, writer):
    write = _writers(mbs)[writer]
    for name in ("run.rrd", "empty.rrd"):
        path = tmp_path / name
        if name == "run.rrd":
            write(path, False)
        else:
            path.touch()
        write(path, False)
        assert path.read_bytes()[:4] in RRD_MAGIC
