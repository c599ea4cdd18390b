"""Ensembles: the same bits as one-by-one solves in any thread count, and the Dask
example on a local cluster of two worker processes."""

import pathlib
import sys

import numpy as np
import pytest

from tangent_ode import solve_ensemble, solve_ivp

LORENZ = ["x' = s*(y - x)", "y' = x*(r - z) - y", "z' = x*y - b*z"]
EXAMPLES = pathlib.Path(__file__).resolve().parents[1] / "examples"


def ensemble(r, threads, **kw):
    return solve_ensemble(LORENZ, (0, 10), [1.0, 1.0, 1.0],
                          params={"s": 10.0, "r": r, "b": 8 / 3},
                          rtol=1e-9, atol=1e-12, threads=threads, **kw)


def test_ensemble_is_bitwise_the_single_solves_in_any_thread_count():
    r = np.linspace(1.0, 30.0, 64)
    one, two = ensemble(r, 1), ensemble(r, 2)
    assert one.y.shape == (64, 3)
    assert np.array_equal(one.y, two.y) and np.array_equal(one.nfev, two.nfev)
    for k in (0, 31, 63):
        single = solve_ivp(LORENZ, (0, 10), [1.0, 1.0, 1.0], method="dop853",
                           rtol=1e-9, atol=1e-12, params={"s": 10.0, "r": r[k], "b": 8 / 3})
        assert np.array_equal(single.y[:, -1], one.y[k])
    assert np.all(one.status == 0)


def test_ensemble_at_output_times_and_over_initial_values():
    y0s = np.array([[1.0, 0.0], [0.0, 1.0], [2.0, 0.0]])
    t = np.linspace(0, 3, 7)
    res = solve_ensemble(["x' = v", "v' = -x"], (0, 3), y0s, t_eval=t, rtol=1e-10, atol=1e-12)
    assert res.y.shape == (3, 2, 7)
    assert np.max(np.abs(res.y[0, 0] - np.cos(t))) < 1e-8
    assert np.max(np.abs(res.y[1, 0] - np.sin(t))) < 1e-8
    assert np.max(np.abs(res.y[2, 0] - 2 * np.cos(t))) < 1e-8


def test_ensemble_errors_name_the_solve_or_the_shape():
    with pytest.raises(ValueError, match="params"):
        solve_ensemble(LORENZ, (0, 1), [1.0, 1.0, 1.0], params={"s": [1.0, 2.0], "r": [1.0, 2.0, 3.0], "b": 1.0})
    with pytest.raises(ValueError, match="columns"):
        solve_ensemble(LORENZ, (0, 1), np.ones((4, 2)), params={"s": 1.0, "r": 1.0, "b": 1.0})
    # A solve that blows up is status −1 with NaN, the others unharmed.
    res = solve_ensemble(["y' = a*y^2"], (0, 2), [1.0], params={"a": [0.1, 1.0]})
    assert list(res.status) == [0, -1] and np.isnan(res.y[1, 0]) and np.isfinite(res.y[0, 0])


def test_the_dask_example_on_two_worker_processes():
    distributed = pytest.importorskip("dask.distributed")
    sys.path.insert(0, str(EXAMPLES))
    try:
        import dask_sweep
    finally:
        sys.path.pop(0)
    r = np.linspace(0.5, 30.0, 40)
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       dashboard_address=None)
    with cluster, distributed.Client(cluster) as client:
        assert len(client.scheduler_info()["workers"]) == 2
        # The workers import the example's module as they would an installed one.
        client.upload_file(str(EXAMPLES / "dask_sweep.py"))
        y = dask_sweep.sweep(client, r, chunks=4)
    assert np.array_equal(y, dask_sweep.solve_slice(r))
