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


@pytest.fixture(scope="session")
def dask_executor():
    """The executor of a Dask LocalCluster of 2 worker processes, one thread each (the test extra installs Dask)."""
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            yield client.get_executor()
