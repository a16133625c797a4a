"""BLAS on one thread, as a simulation's areas want it."""

from threadpoolctl import threadpool_limits

ONE_BLAS_THREAD = {"limits": 1, "user_api": "blas"}


def single_threaded_blas():
    """A context in which BLAS runs on one thread, as a simulation should:
    the areas' linear algebra is on matrices of at most a few hundred rows,
    too small to split, and a second BLAS thread only contends with the
    renderer's (docs/performance.md)."""
    return threadpool_limits(**ONE_BLAS_THREAD)
