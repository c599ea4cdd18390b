"""tangent_ode.solve_ivp on its own: exact solutions, the published ROBER reference,
typed equations against callbacks, events, dense output, errors and pickling."""

import pickle

import numpy as np
import pytest

from tangent_ode import methods, solve_ivp

ROBER = [
    "y1' = -0.04*y1 + 1e4*y2*y3",
    "y2' = 0.04*y1 - 1e4*y2*y3 - 3e7*y2^2",
    "y3' = 3e7*y2^2",
]
# Hairer & Wanner's reference at t = 1e11 (docs/reference-problems.md).
ROBER_END = np.array([0.2083340149701255e-07, 0.8333360770334713e-13, 0.9999999791665050])


def rober(t, y):
    return [-0.04 * y[0] + 1e4 * y[1] * y[2],
            0.04 * y[0] - 1e4 * y[1] * y[2] - 3e7 * y[1] ** 2,
            3e7 * y[1] ** 2]


@pytest.mark.parametrize("method", ["RK45", "DOP853", "tsit5", "vern9"])
def test_harmonic_oscillator_to_its_exact_solution(method):
    sol = solve_ivp(lambda t, y: [y[1], -y[0]], (0, 10), [1.0, 0.0], method=method,
                    rtol=1e-10, atol=1e-12, dense_output=True)
    assert sol.success and sol.status == 0
    assert abs(sol.y[0, -1] - np.cos(10)) < 1e-8
    t = np.linspace(0, 10, 101)
    assert np.max(np.abs(sol.sol(t)[0] - np.cos(t))) < 1e-8
    assert sol.sol(2.5).shape == (2,)


@pytest.mark.parametrize("method", ["Radau", "BDF", "rodas5p"])
def test_rober_text_and_callbacks_reach_the_reference(method):
    text = solve_ivp(ROBER, (0, 1e11), [1, 0, 0], method=method, rtol=1e-8, atol=1e-14)
    call = solve_ivp(rober, (0, 1e11), [1, 0, 0], method=method, rtol=1e-8, atol=1e-14)
    for sol in (text, call):
        assert sol.success
        # Relative error in each component, y2 ≈ 8e-14 included.
        rel = np.abs(sol.y[:, -1] - ROBER_END) / ROBER_END
        assert np.max(rel) < 1e-4, rel
    # The symbolic Jacobian of the typed equations is exact; the callbacks' is
    # differenced, so the step sequences differ a little, not the answer.
    assert text.njev > 0 and call.njev > 0


def test_typed_and_callback_solves_take_the_same_steps_with_an_explicit_method():
    f = lambda t, y, k: [y[1], -k * y[0]]  # noqa: E731
    a = solve_ivp(f, (0, 5), [1.0, 0.0], method="DOP853", rtol=1e-9, atol=1e-12, args=(4.0,))
    b = solve_ivp(["x' = v", "v' = -k*x"], (0, 5), {"x": 1.0, "v": 0.0}, method="DOP853",
                  rtol=1e-9, atol=1e-12, params={"k": 4.0})
    assert np.array_equal(a.t, b.t)
    assert np.max(np.abs(a.y - b.y)) < 1e-14
    assert abs(b.y[0, -1] - np.cos(2 * 5)) < 1e-8


def test_terminal_event_with_a_direction():
    def ground(t, y):
        return y[0]
    ground.terminal = True
    ground.direction = -1
    sol = solve_ivp(lambda t, y: [y[1], -9.81], (0, 10), [10.0, 0.0], events=ground,
                    rtol=1e-10, atol=1e-12)
    assert sol.status == 1 and sol.message == "A termination event occurred."
    assert abs(sol.t_events[0][0] - np.sqrt(2 * 10 / 9.81)) < 1e-9
    assert sol.y_events[0].shape == (1, 2)
    assert sol.t[-1] == sol.t_events[0][0]


def test_terminal_after_two_crossings():
    def zero(t, y):
        return y[0]
    zero.terminal = 2
    sol = solve_ivp(lambda t, y: [y[1], -y[0]], (0, 20), [1.0, 0.0], events=zero,
                    rtol=1e-10, atol=1e-12)
    assert sol.status == 1
    assert np.allclose(sol.t_events[0], [np.pi / 2, 3 * np.pi / 2], atol=1e-8)


def test_t_eval_and_complex_state():
    t = np.linspace(0, 1, 11)
    sol = solve_ivp(lambda t, y: 1j * y, (0, 1), [1.0 + 0j], t_eval=t, rtol=1e-10, atol=1e-12)
    assert np.array_equal(sol.t, t)
    assert np.max(np.abs(sol.y[0] - np.exp(1j * t))) < 1e-8


def test_a_python_exception_propagates_unchanged():
    class Mine(Exception):
        pass

    def f(t, y):
        if t > 0.5:
            raise Mine("from fun")
        return -y
    with pytest.raises(Mine, match="from fun"):
        solve_ivp(f, (0, 1), [1.0])


@pytest.mark.parametrize("kwargs, message", [
    ({"atol": -1.0}, "atol"),
    ({"method": "nosuch"}, "nosuch"),
    ({"atol": [1.0, 2.0, 3.0]}, "atol"),
])
def test_bad_input_raises_value_error_naming_it(kwargs, message):
    with pytest.raises(ValueError, match=message):
        solve_ivp(lambda t, y: -y, (0, 1), [1.0, 2.0], **kwargs)


def test_a_malformed_equation_names_the_token():
    with pytest.raises(ValueError, match=r"\*\)"):
        solve_ivp(["x' = (2*)"], (0, 1), [1.0])


def test_a_wrong_length_from_fun_is_an_error():
    with pytest.raises(ValueError, match="returned 3 values"):
        solve_ivp(lambda t, y: [1.0, 2.0, 3.0], (0, 1), [1.0, 2.0])


def test_a_failed_solve_is_status_minus_one_with_what_it_computed():
    # y' = y² from 1 blows up at t = 1.
    sol = solve_ivp(["y' = y^2"], (0, 2), [1.0], rtol=1e-8, atol=1e-10)
    assert sol.status == -1 and not sol.success
    assert 0.999 < sol.t[-1] < 1.001
    assert "t = 0.99" in sol.message or "t = 1" in sol.message


def test_results_pickle_with_their_dense_output():
    sol = solve_ivp(ROBER, (0, 1.0), [1, 0, 0], method="Radau", dense_output=True)
    back = pickle.loads(pickle.dumps(sol))
    assert np.array_equal(back.y, sol.y) and back.message == sol.message
    t = np.linspace(0, 1, 17)
    assert np.array_equal(back.sol(t), sol.sol(t))
    z = solve_ivp(lambda t, y: 1j * y, (0, 1), [1.0 + 0j], dense_output=True)
    assert np.array_equal(pickle.loads(pickle.dumps(z)).sol(t), z.sol(t))


def test_methods_lists_every_family():
    ms = {m["name"]: m for m in methods()}
    assert ms["dop853"]["order"] == 8 and not ms["dop853"]["implicit"]
    assert ms["radau5"]["implicit"] and ms["radau5"]["order"] == 5
    assert "auto" in ms


def test_stability_reproduces_the_reference_facts():
    from tangent_ode import stability
    # docs/reference-problems.md: RK4's real interval 2.7853, imaginary 2√2.
    rk4 = stability("rk4")
    assert abs(rk4["real_interval"] + 2.785293563405282) < 1e-6
    assert abs(rk4["imag_interval"] - 2 * np.sqrt(2)) < 1e-6
    assert not rk4["a_stable"]
    # |R(z)| of explicit Euler on the grid is |1 + z| exactly.
    eu = stability("euler", re=(-3, 1), im=(-2, 2), n=(41, 21))
    x, y = np.meshgrid(eu["re"], eu["im"])
    assert eu["abs_r"].shape == (21, 41)
    assert np.max(np.abs(eu["abs_r"] - np.abs(1 + x + 1j * y))) < 1e-12
    r5 = stability("radau5")
    assert r5["a_stable"] and r5["l_stable"]
    b3 = stability("bdf3")
    assert abs(b3["alpha_degrees"] - 86.03) < 0.01 and b3["abs_r"] is None
    with pytest.raises(ValueError, match="zero-stable"):
        stability("bdf7")
    # The Adams method at order 1 (AB1, then AM2, locally extrapolated) is Heun's
    # method: the spectral radius of its step is |1 + z + z²/2|.
    a1 = stability("adams1", re=(-3, 1), im=(-2, 2), n=(41, 21))
    x, y = np.meshgrid(a1["re"], a1["im"])
    z = x + 1j * y
    assert np.max(np.abs(a1["abs_r"] - np.abs(1 + z + z * z / 2))) < 1e-12
    assert abs(a1["real_interval"] + 2) < 1e-9 and a1["order"] == 2
    with pytest.raises(ValueError, match="order varies"):
        stability("adams")


def test_work_precision_errors_fall_with_the_tolerance():
    from tangent_ode import work_precision
    runs = work_precision(["x' = v", "v' = -x"], (0, 10), [1.0, 0.0], ["dopri5", "rk4"],
                          rtols=[1e-4, 1e-8], reference=[np.cos(10), -np.sin(10)],
                          steps=[100, 1000])
    by = {(r["method"], r["rtol"] or r["h"]): r for r in runs}
    assert all(r["status"] == "ok" for r in runs)
    assert by[("dopri5", 1e-8)]["error"] < 1e-7 < by[("dopri5", 1e-4)]["error"]
    # rk4 with 10x the steps: the error falls by about 10^4.
    ratio = by[("rk4", 0.1)]["error"] / by[("rk4", 0.01)]["error"]
    assert 5e3 < ratio < 2e4
