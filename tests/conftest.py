import pytest
from threadpoolctl import threadpool_limits


@pytest.fixture(autouse=True, scope="session")
def _single_threaded_blas():
    """Tiny matrices everywhere: a multi-threaded BLAS only adds overhead on 2 shared cores."""
    with threadpool_limits(limits=1, user_api="blas"):
        yield
