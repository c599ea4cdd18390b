"""Fixtures and marks SciPy's own test module (run by test_scipy_ivp.py) expects from
SciPy's conftest."""

import pytest


def pytest_configure(config):
    for mark in ("thread_unsafe", "fail_slow", "slow", "xslow"):
        config.addinivalue_line("markers", f"{mark}: a mark of SciPy's test suite")


@pytest.fixture
def num_parallel_threads():
    return 1
