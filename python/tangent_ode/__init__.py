"""Tangent's ODE solvers from Python.

``solve_ivp`` takes SciPy's signature and returns SciPy's result fields, so code
written for ``scipy.integrate.solve_ivp`` runs unchanged; ``fun`` may also be the
equations as text (``["x' = v", "v' = -k*x"]`` with ``params={"k": 4.0}``), which are
compiled once in Rust, given their symbolic Jacobian, and integrated without the GIL.
``solve_ensemble`` runs many such solves on every core.
"""

from __future__ import annotations

import math
import os
import warnings

import numpy as np

from . import _core
from ._core import DenseOutput

__all__ = ["solve_ivp", "solve_ensemble", "run_scene", "stability", "work_precision", "methods", "OdeResult", "DenseOutput", "SCIPY_METHODS"]

#: SciPy's method names and the Tangent method each runs (any Tangent name works too).
SCIPY_METHODS = dict(_core.SCIPY_METHODS)


class OdeResult(dict):
    """A solve's result: SciPy's fields (``t, y, sol, t_events, y_events, nfev, njev,
    nlu, status, message, success``) as attributes and as keys; picklable."""

    def __getattr__(self, name):
        try:
            return self[name]
        except KeyError as e:
            raise AttributeError(name) from e

    def __setattr__(self, name, value):
        self[name] = value

    def __repr__(self):
        keys = ", ".join(sorted(self))
        return f"OdeResult({keys})"

    def __reduce__(self):
        return (OdeResult, (dict(self),))


def methods():
    """Every method, as a list of dicts (name, family, order, stages, implicit,
    adaptive, dense_order, ...), ready for ``pandas.DataFrame``."""
    return _core.methods()


def _method_name(method):
    if isinstance(method, str):
        return SCIPY_METHODS.get(method, method)
    name = getattr(method, "__name__", None)
    if name in SCIPY_METHODS:
        return SCIPY_METHODS[name]
    raise ValueError(f"method {method!r}: give a method name (a SciPy name such as 'RK45' or any of tangent_ode.methods())")


_BIG = np.finfo(float).max


def _span(t_span, allow_infinite=False):
    try:
        t0, t1 = (float(t) for t in t_span)
    except (TypeError, ValueError) as e:
        raise ValueError("t_span must be a pair of numbers (t0, tf)") from e
    # math, not numpy: on two floats numpy's ufuncs cost a microsecond each.
    if allow_infinite and math.isfinite(t0) and math.isinf(t1):
        # SciPy integrates towards an infinite end until a terminal event: the library
        # takes the largest finite time instead.
        t1 = math.copysign(_BIG, t1)
    return t0, t1


def _rtol(rtol):
    rtol = np.asarray(rtol, dtype=float)
    if np.any(rtol < 100 * np.finfo(float).eps):
        warnings.warn("At least one element of `rtol` is too small. "
                      f"Setting `rtol = np.maximum(rtol, {100 * np.finfo(float).eps})`.",
                      stacklevel=3)
        rtol = np.maximum(rtol, 100 * np.finfo(float).eps)
    # One relative tolerance for all components: an array's smallest, so that no
    # component gets less accuracy than it asked for.
    return float(np.min(rtol))


_EPS100 = 100 * np.finfo(float).eps


def _tolerances(rtol, atol, n):
    if isinstance(rtol, (int, float)) and isinstance(atol, (int, float)):
        # Numbers, the common case, without numpy's array machinery (a few µs a call).
        if atol < 0:
            raise ValueError("`atol` must be positive.")
        if not rtol >= _EPS100:
            return _rtol(rtol), [float(atol)]
        return float(rtol), [float(atol)]
    atol = np.asarray(atol, dtype=float)
    if atol.ndim > 1 or (atol.ndim == 1 and atol.shape[0] != n):
        raise ValueError(f"`atol` has wrong shape: {atol.shape}; expected a number or {n} values")
    if np.any(atol < 0):
        raise ValueError("`atol` must be positive.")
    return _rtol(rtol), [float(a) for a in np.atleast_1d(atol)]


def _args(args):
    if args is None:
        return None
    try:
        _ = [*(args)]
    except TypeError as e:
        raise TypeError("Supplied 'args' cannot be unpacked. Please supply `args` "
                        f"as a tuple (e.g. `args=({args},)`)") from e
    return tuple(args)


def _with_args(f, args):
    if f is None or not args:
        return f
    return lambda t, y: f(t, y, *args)


def _events(events, args, wrap=None):
    if events is None:
        return []
    if callable(events):
        events = [events]
    out = []
    for e in events:
        if not callable(e):
            raise ValueError("each event must be callable")
        g = _with_args(e, args)
        if wrap is not None:
            g = wrap(g)
        if g is not e:
            # A wrapper carries the event's SciPy attributes.
            for attr in ("terminal", "direction"):
                if hasattr(e, attr):
                    setattr(g, attr, getattr(e, attr))
        out.append(g)
    return out


def _is_text(fun):
    return isinstance(fun, str) or (
        isinstance(fun, (list, tuple)) and len(fun) > 0 and all(isinstance(s, str) for s in fun)
    )


def _equations(fun):
    if isinstance(fun, str):
        return [line for line in (s.strip() for s in fun.replace(";", "\n").splitlines()) if line]
    return list(fun)


class _ComplexDense:
    """A complex solve's dense output over the real one of twice its size."""

    def __init__(self, inner, n):
        self._inner, self._n = inner, n
        self.t_min, self.t_max = inner.t_min, inner.t_max

    def __call__(self, t):
        y = self._inner(t)
        return y[: self._n] + 1j * y[self._n:]


class _ConstantDense:
    """The dense output of a solve with nothing to integrate."""

    def __init__(self, y, t0, t1):
        self._y = np.asarray(y, dtype=float)
        self.t_min, self.t_max = min(t0, t1), max(t0, t1)

    def __call__(self, t):
        t = np.asarray(t)
        if t.ndim == 0:
            return self._y.copy()
        return np.repeat(self._y[:, None], t.size, axis=1)


def _empty_result(y0, t0, t1, t_eval, dense_output, events):
    t = np.asarray(t_eval if t_eval is not None else [t0, t1], dtype=float)
    return OdeResult(
        t=t, y=np.zeros((0, t.size)),
        sol=_ConstantDense(y0, t0, t1) if dense_output else None,
        t_events=[np.zeros(0) for _ in events] if events else None,
        y_events=[np.zeros((0, 0)) for _ in events] if events else None,
        nfev=0, njev=0, nlu=0, status=0,
        message="The solver successfully reached the end of the integration interval.",
        success=True, method="none")


def solve_ivp(
    fun,
    t_span,
    y0,
    method="RK45",
    t_eval=None,
    dense_output=False,
    events=None,
    vectorized=False,
    args=None,
    *,
    rtol=1e-3,
    atol=1e-6,
    jac=None,
    jac_sparsity=None,
    first_step=None,
    max_step=np.inf,
    min_step=0.0,
    params=None,
    mass=None,
    consistent_init=False,
    **options,
):
    """Solve an initial value problem, as ``scipy.integrate.solve_ivp`` does.

    ``fun(t, y, *args)`` returns dy/dt; or ``fun`` is the equations as text, one
    ``"name' = expression"`` per component (a list, or one string with a line each),
    with constants in ``params`` (a dict) and ``y0`` a sequence in equation order or a
    dict by name. ``method`` is a SciPy name (RK45, RK23, DOP853, Radau, BDF, LSODA)
    or any Tangent method (``methods()``). Bad input raises ``ValueError`` with the
    library's message; a solve that fails returns ``status = -1`` and that message; an
    exception raised inside ``fun``, ``jac`` or an event propagates unchanged.

    Beyond SciPy: ``mass`` (an (n, n) array or sparse matrix) solves M·y' = f(t, y),
    a differential-algebraic system when M is singular (methods Radau, BDF, LSODA and
    Tangent's radau5, bdf, ndf, rodas4, rodas5p); with text equations an equation
    ``"0 = expression"`` is algebraic. ``consistent_init=True`` computes the algebraic
    components of ``y0`` instead of refusing values that miss the algebraic equations.

    Differences from SciPy: an array ``rtol`` acts as its smallest element; a complex
    ``y0`` is integrated as its real and imaginary parts (``jac`` then must be the
    complex Jacobian of a holomorphic ``fun``); ``lband``/``uband`` are accepted and
    ignored.
    """
    for key in options:
        if key not in ("lband", "uband"):
            raise TypeError(f"solve_ivp() got an unexpected keyword argument '{key}'")
    t0, t1 = _span(t_span, allow_infinite=True)
    args = _args(args)
    name = _method_name(method)
    if t_eval is not None:
        t_eval = np.asarray(t_eval, dtype=float)
        if t_eval.ndim != 1:
            raise ValueError("`t_eval` must be 1-dimensional.")
        t_eval = [float(t) for t in t_eval]
    if first_step is not None:
        first_step = float(first_step)
        if not first_step > 0:
            raise ValueError("`first_step` must be positive.")
        if first_step > abs(t1 - t0):
            raise ValueError("`first_step` exceeds bounds.")
    max_step = float(max_step)
    if not max_step > 0:
        raise ValueError("`max_step` must be positive.")
    if _is_text(fun):
        eqs = _equations(fun)
        pars = [(str(k), float(v)) for k, v in (params or {}).items()]
        rtol_, atol_ = _tolerances(rtol, atol, len(eqs))
        if isinstance(y0, dict):
            y0_ = dict(y0)
        elif isinstance(y0, (list, tuple)) and all(isinstance(v, (int, float)) for v in y0):
            # A flat list of numbers, the common case, without building an array.
            y0_ = [float(v) for v in y0]
        else:
            y0_ = [float(v) for v in np.ravel(y0)]
        if mass is not None:
            raise ValueError("mass is for a callable fun; text equations write 0 = ... instead")
        d = _core.solve_text(eqs, pars, t0, t1, y0_, name, t_eval, bool(dense_output),
                             _events(events, args), rtol_, atol_, first_step, max_step,
                             float(min_step), bool(consistent_init))
        return _finish(OdeResult(d), t_eval)
    if params is not None:
        raise ValueError("params is for equations given as text; pass args to a callable fun")
    y0 = np.asarray(y0)
    if y0.ndim != 1:
        raise ValueError("`y0` must be 1-dimensional.")
    if not np.isfinite(y0).all():
        raise ValueError("All components of the initial state `y0` must be finite.")
    if y0.size == 0:
        return _empty_result(y0, t0, t1, t_eval, dense_output, events)
    f = _with_args(fun, args)
    j = _with_args(jac, args) if callable(jac) else None
    constant_jac = jac is not None and not callable(jac)
    n = y0.shape[0]
    rtol_, atol_ = _tolerances(rtol, atol, n)
    complex_ = np.iscomplexobj(y0)
    if constant_jac:
        J = np.asarray(jac.toarray() if hasattr(jac, "toarray") else jac)
        if J.shape != (n, n):
            raise ValueError(f"`jac` has shape {J.shape}; expected ({n}, {n})")
        j = lambda t, y: J  # noqa: E731
    wrap_event = None
    if complex_:
        # The real system of twice the size: y = u + iv, f = Re f + i Im f, and for a
        # holomorphic f the Jacobian [[Re J, -Im J], [Im J, Re J]].
        f = _complex_fun(f, n)
        if j is not None:
            j = _complex_jac(j)
        wrap_event = lambda g: (lambda t, y: g(t, y[:n] + 1j * y[n:]))  # noqa: E731
        y0 = np.concatenate([y0.real, y0.imag])
        atol_ = atol_ * 2 if len(atol_) > 1 else atol_
    M = None
    if mass is not None:
        M = np.asarray(mass.toarray() if hasattr(mass, "toarray") else mass, dtype=float)
        if M.shape != (n, n):
            raise ValueError(f"`mass` has shape {M.shape}; expected ({n}, {n})")
        if complex_:
            M = np.block([[M, np.zeros_like(M)], [np.zeros_like(M), M]])
        M = [float(v) for v in M.ravel(order="F")]
    sparsity = None
    if jac_sparsity is not None and j is None:
        S = jac_sparsity.toarray() if hasattr(jac_sparsity, "toarray") else np.asarray(jac_sparsity)
        if S.shape != (n, n):
            raise ValueError(f"`jac_sparsity` has shape {S.shape}; expected ({n}, {n})")
        if complex_:
            S = np.block([[S, S], [S, S]])
        sparsity = [(int(r), int(c)) for r, c in np.argwhere(S != 0)]
    d = _core.solve_callbacks(f, t0, t1, [float(v) for v in y0], name, t_eval,
                              bool(dense_output), _events(events, args, wrap_event),
                              bool(vectorized), rtol_, atol_, j, sparsity, first_step,
                              max_step, float(min_step), M, bool(consistent_init))
    res = OdeResult(d)
    if constant_jac:
        # A constant matrix is copied, never evaluated (SciPy counts it so too).
        res.njev = 0
    if complex_:
        res.y = res.y[:n] + 1j * res.y[n:]
        if res.y_events is not None:
            res.y_events = [ye[:, :n] + 1j * ye[:, n:] for ye in res.y_events]
        if res.sol is not None:
            res.sol = _ComplexDense(res.sol, n)
    return _finish(res, t_eval)


def _complex_fun(f, n):
    def real(t, y):
        z = np.asarray(f(t, y[:n] + 1j * y[n:]), dtype=complex)
        return np.concatenate([z.real, z.imag])
    return real


def _complex_jac(j):
    def real(t, y):
        n = y.shape[0] // 2
        m = j(t, y[:n] + 1j * y[n:])
        m = np.asarray(m.toarray() if hasattr(m, "toarray") else m, dtype=complex)
        return np.block([[m.real, -m.imag], [m.imag, m.real]])
    return real


def _finish(res, t_eval):
    # SciPy gives empty lists when t_eval asked for times the solve never reached.
    if t_eval is not None and res.t.size == 0:
        res.t, res.y = [], []
    return res


def solve_ensemble(
    equations,
    t_span,
    y0s,
    params=None,
    method="dop853",
    t_eval=None,
    *,
    rtol=1e-6,
    atol=1e-9,
    first_step=None,
    max_step=np.inf,
    min_step=0.0,
    threads=None,
):
    """Many solves of one set of typed equations, on ``threads`` threads (all cores by
    default), each the same bits as the single ``solve_ivp`` it stands for.

    ``y0s`` is (k, n) or one state (n,) for all; ``params`` maps each parameter to k
    values or to one value for all. Returns an :class:`OdeResult` with ``y`` the end
    states (k, n), or the states at ``t_eval`` (k, n, m), and per solve ``status``,
    ``message``, ``nfev`` and ``t_end``.
    """
    t0, t1 = _span(t_span)
    eqs = _equations(equations)
    params = dict(params or {})
    names = [str(k) for k in params]
    cols = [np.atleast_1d(np.asarray(v, dtype=float)) for v in params.values()]
    y0s = np.asarray(y0s, dtype=float)
    k = max([y0s.shape[0] if y0s.ndim == 2 else 1] + [c.shape[0] for c in cols])
    if y0s.ndim == 1:
        y0s = np.broadcast_to(y0s, (k, y0s.shape[0]))
    if y0s.ndim != 2 or y0s.shape[0] not in (1, k):
        raise ValueError(f"y0s has shape {y0s.shape}; expected (k, n) or (n,)")
    y0s = np.ascontiguousarray(np.broadcast_to(y0s, (k, y0s.shape[1])))
    for name, c in zip(names, cols):
        if c.ndim != 1 or c.shape[0] not in (1, k):
            raise ValueError(f"params[{name!r}] has {c.shape[0]} values for {k} solves")
    P = np.ascontiguousarray(
        np.column_stack([np.broadcast_to(c, (k,)) for c in cols]) if cols else np.zeros((k, 0))
    )
    rtol_, atol_ = _tolerances(rtol, atol, y0s.shape[1])
    if t_eval is not None:
        t_eval = [float(t) for t in np.asarray(t_eval, dtype=float).ravel()]
    d = _core.solve_ensemble(eqs, names, y0s, P, t0, t1, _method_name(method), t_eval,
                             rtol_, atol_, first_step, float(max_step), float(min_step),
                             threads)
    return OdeResult(d)


def run_scene(scene, seed=None, integrator=None):
    """Runs a particle scene (a path to a scene file, or its TOML text) to its end.

    Returns an :class:`OdeResult` with ``columns`` (``frame, t, id, x, y, z, vx, vy,
    vz`` and the scene's attributes), ``frames`` (one (particles, columns) array per
    frame: the command line's ``particles.csv``, frame by frame), ``t`` (the frames'
    times), and ``status``/``message`` (-1 and the cause if the run failed mid-way,
    with the frames computed before it). A malformed scene raises ``ValueError``
    naming the key and line.
    """
    if isinstance(scene, os.PathLike) or (isinstance(scene, str) and "\n" not in scene
                                          and "=" not in scene):
        with open(scene, encoding="utf-8") as f:
            text = f.read()
    else:
        text = str(scene)
    return OdeResult(_core.run_scene(text, seed, integrator))


def stability(method, re=(-5.0, 1.0), im=(-4.0, 4.0), n=(301, 301)):
    """A method's linear stability, as ``tangent study stability`` gives it.

    Returns a dict: ``name, order, stages, real_interval, imag_interval, a_stable,
    l_stable, alpha_degrees`` (BDF's A(α)), and for a Runge–Kutta method ``abs_r``,
    |R(z)| on the grid ``re`` × ``im`` (axes ``re``, ``im``; rows along Im z), ready for
    ``matplotlib.pyplot.contourf(d["re"], d["im"], d["abs_r"], levels=[0, 1])`` (for
    ``adams1`` … ``adams12``, the Adams method at that order, ``abs_r`` is the spectral
    radius of its step); for ``bdf1`` … ``bdf6``, the boundary locus ``locus_re``,
    ``locus_im`` instead.
    """
    nx, ny = (n, n) if isinstance(n, int) else n
    return _core.stability(str(method), (float(re[0]), float(re[1])),
                           (float(im[0]), float(im[1])), int(nx), int(ny))


def work_precision(equations, t_span, y0, methods, rtols=None, *, params=None, eta=1.0,
                   reference=None, steps=(50, 100, 200, 400, 800, 1600), budget=0.05):
    """Error against work for equations typed as text, measured in Rust.

    Every adaptive method runs over ``rtols`` (default 1e-3 … 1e-10, atol = eta·rtol),
    every fixed-step one over ``steps`` equal steps. Each run's end-point error is
    ``max_i |y_i - ref_i| / (|ref_i| + eta)`` against ``reference`` (by default a vern9
    run at rtol 1e-13, or radau5 at 1e-12 when a method is implicit), with the L2 error
    over 100 times, the median time of a solve and its f evaluations: a list of dicts,
    one per run, ready for ``pandas.DataFrame``.
    """
    t0, t1 = _span(t_span)
    eqs = _equations(equations)
    pars = [(str(k), float(v)) for k, v in (params or {}).items()]
    names = [_method_name(m) for m in ([methods] if isinstance(methods, str) else methods)]
    info = {m["name"]: m for m in _core.methods()}
    stiff = any(info.get(m, {}).get("implicit", False) for m in names)
    if rtols is None:
        rtols = [10.0 ** -k for k in range(3, 11)]
    y0_ = dict(y0) if isinstance(y0, dict) else [float(v) for v in np.ravel(y0)]
    ref = None if reference is None else [float(v) for v in np.ravel(reference)]
    return _core.work_precision(eqs, pars, t0, t1, y0_, names, [float(r) for r in rtols],
                                [int(s) for s in steps], float(eta), ref, stiff, float(budget))
