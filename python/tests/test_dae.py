"""Differential-algebraic systems from Python: a mass matrix beside a callable fun, and
algebraic equations "0 = ..." in the text path, against ROBER's reference at t = 40."""

import numpy as np
import pytest

from tangent_ode import solve_ivp

# ROBER at t = 40 (ode/data/references.md; SciPy Radau at rtol 1e-13, CVODE to 1e-11).
REF = np.array([0.7158270687194038, 9.185534764557768e-06, 0.28416374574582975])


def rober_dae(t, y):
    return [
        -0.04 * y[0] + 1e4 * y[1] * y[2],
        0.04 * y[0] - 1e4 * y[1] * y[2] - 3e7 * y[1] ** 2,
        y[0] + y[1] + y[2] - 1.0,
    ]


TEXT = [
    "y1' = -0.04*y1 + 1e4*y2*y3",
    "y2' = 0.04*y1 - 1e4*y2*y3 - 3e7*y2^2",
    "0 = y1 + y2 + y3 - 1",
]


def close(y):
    return np.max(np.abs(y - REF) / (REF + 1e-6))


@pytest.mark.parametrize("method", ["Radau", "BDF", "LSODA", "rodas5p"])
def test_a_singular_mass_matrix_solves_rober_as_a_dae(method):
    M = np.diag([1.0, 1.0, 0.0])
    r = solve_ivp(rober_dae, (0, 40), [1, 0, 0], method=method, rtol=1e-8, atol=1e-12, mass=M)
    assert r.success, r.message
    assert close(r.y[:, -1]) < 1e-6
    # The algebraic equation holds at every output point.
    assert np.max(np.abs(r.y.sum(axis=0) - 1)) < 1e-12


def test_text_equations_with_an_algebraic_one():
    r = solve_ivp(TEXT, (0, 40), {"y1": 1, "y2": 0, "y3": 0}, method="Radau", rtol=1e-8, atol=1e-12)
    assert r.success, r.message
    assert close(r.y[:, -1]) < 1e-6


def test_an_inconsistent_start_is_refused_or_corrected():
    with pytest.raises(ValueError, match="inconsistent initial value.*component 2"):
        solve_ivp(TEXT, (0, 40), [1, 0, 0.5], method="BDF", rtol=1e-8, atol=1e-12)
    r = solve_ivp(TEXT, (0, 40), [1, 0, 0.5], method="BDF", rtol=1e-8, atol=1e-12,
                  consistent_init=True)
    assert abs(r.y[2, 0]) < 1e-14 and close(r.y[:, -1]) < 1e-6
    r = solve_ivp(rober_dae, (0, 40), [1, 0, 0.5], method="Radau", rtol=1e-8, atol=1e-12,
                  mass=np.diag([1.0, 1.0, 0.0]), consistent_init=True)
    assert abs(r.y[2, 0]) < 1e-14 and close(r.y[:, -1]) < 1e-6


def test_explicit_methods_and_bad_mass_matrices_are_refused():
    with pytest.raises(ValueError, match="explicit and cannot solve a differential-algebraic"):
        solve_ivp(rober_dae, (0, 1), [1, 0, 0], method="RK45", mass=np.diag([1.0, 1.0, 0.0]))
    with pytest.raises(ValueError, match="`mass` has shape"):
        solve_ivp(rober_dae, (0, 1), [1, 0, 0], method="Radau", mass=np.eye(2))
    with pytest.raises(ValueError, match="mass: bad mass matrix"):
        solve_ivp(rober_dae, (0, 1), [1, 0, 0], method="Radau", mass=np.diag([1.0, np.nan, 0]))


def test_a_regular_mass_matrix_scales_the_derivative():
    # 2·y' = −2y is y' = −y.
    r = solve_ivp(lambda t, y: -2 * y, (0, 1), [1.0], method="Radau", rtol=1e-10, atol=1e-12,
                  mass=[[2.0]])
    assert abs(r.y[0, -1] - np.exp(-1)) < 1e-9
