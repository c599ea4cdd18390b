"""A parameter sweep of the Lorenz system spread over a Dask cluster.

Each task is one ``solve_ensemble`` call over a slice of the parameter values; it runs
in Rust on the worker's cores without the GIL, and its result (plain arrays) pickles
back. The answer is the same bits as one ``solve_ensemble`` over all the values, on one
machine or many.

    python python/examples/dask_sweep.py            # a local cluster of 2 processes
    python python/examples/dask_sweep.py tcp://scheduler:8786
"""

import sys

import numpy as np

from tangent_ode import solve_ensemble

LORENZ = ["x' = s*(y - x)", "y' = x*(r - z) - y", "z' = x*y - b*z"]


def solve_slice(r):
    """End states of the Lorenz system for these values of r."""
    res = solve_ensemble(LORENZ, (0.0, 10.0), [1.0, 1.0, 1.0],
                         params={"s": 10.0, "r": r, "b": 8.0 / 3.0},
                         rtol=1e-9, atol=1e-12, threads=1)
    return res.y


def sweep(client, r, chunks):
    """Solves every r, in `chunks` tasks on the cluster behind `client`."""
    futures = client.map(solve_slice, np.array_split(r, chunks))
    return np.concatenate(client.gather(futures))


def main():
    from dask.distributed import Client, LocalCluster

    r = np.linspace(0.5, 30.0, 2000)
    if len(sys.argv) > 1:
        client = Client(sys.argv[1])
    else:
        client = Client(LocalCluster(n_workers=2, threads_per_worker=1, processes=True))
    with client:
        # Ships this module to the workers (not needed where it is installed).
        client.upload_file(__file__)
        y = sweep(client, r, chunks=8)
    print(f"{len(r)} solves; z at t = 10 for r = {r[-1]}: {y[-1, 2]:.6f}")


if __name__ == "__main__":
    main()
