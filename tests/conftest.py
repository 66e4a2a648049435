import exudyn as exu
import pytest


@pytest.fixture
def mbs():
    """A new, empty Exudyn system (its SystemContainer is kept alive for the test)."""
    container = exu.SystemContainer()
    yield container.AddSystem()
    container.Reset()


@pytest.fixture
def control():
    """python-control (pip install "exumodal[control]"): a test that takes this fixture skips without it, the others run."""
    return pytest.importorskip("control")
