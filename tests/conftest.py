"""Settings shared by every test directory."""

import os

from hypothesis import settings

# Property tests draw the same examples on every run, so a CI result can be
# reproduced; `pytest --hypothesis-profile=explore --hypothesis-seed=N` draws others.
settings.register_profile("reproducible", derandomize=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile("reproducible")


def pytest_configure(config) -> None:
    """Give each xdist worker one BLAS and OpenMP thread.

    The workers already use every core (``-n auto``); threads of their own would
    only contend for them. Set in the controller, so the workers inherit it
    before they import NumPy; a variable the user set is kept.
    """
    if getattr(config.option, "numprocesses", None) and "PYTEST_XDIST_WORKER" not in os.environ:
        for name in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
            os.environ.setdefault(name, "1")
