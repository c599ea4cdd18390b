"""Type stubs of the extension module (the Rust side of tangent_ode)."""

from typing import Any, Callable, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

class DenseOutput:
    """sol(t): the state (n,) at a number t, an (n, m) array at m times."""

    t_min: Optional[float]
    t_max: Optional[float]
    n_segments: int
    def __call__(self, t: Union[float, npt.ArrayLike]) -> np.ndarray: ...

def solve_callbacks(
    fun: Callable[..., Any], t0: float, t1: float, y0: Sequence[float], method: str,
    t_eval: Optional[Sequence[float]], dense: bool, events: list, vectorized: bool,
    rtol: float, atol: Sequence[float], jac: Optional[Callable[..., Any]],
    sparsity: Optional[Sequence[tuple[int, int]]], first_step: Optional[float],
    max_step: Optional[float], min_step: Optional[float],
    mass: Optional[Sequence[float]] = None, consistent_init: bool = False,
) -> dict: ...
def solve_text(
    equations: Sequence[str], params: Sequence[tuple[str, float]], t0: float, t1: float,
    y0: Union[Sequence[float], dict], method: str, t_eval: Optional[Sequence[float]],
    dense: bool, events: list, rtol: float, atol: Sequence[float],
    first_step: Optional[float], max_step: Optional[float], min_step: Optional[float],
    consistent_init: bool = False,
) -> dict: ...
def solve_ensemble(
    equations: Sequence[str], param_names: Sequence[str], y0s: np.ndarray,
    params: np.ndarray, t0: float, t1: float, method: str,
    t_eval: Optional[Sequence[float]], rtol: float, atol: Sequence[float],
    first_step: Optional[float], max_step: Optional[float], min_step: Optional[float],
    threads: Optional[int],
) -> dict: ...
def methods() -> list[dict]: ...
def run_scene(text: str, seed: Optional[int], integrator: Optional[str]) -> dict: ...
def stability(method: str, re: tuple[float, float], im: tuple[float, float], nx: int, ny: int) -> dict: ...
def work_precision(
    equations: Sequence[str], params: Sequence[tuple[str, float]], t0: float, t1: float,
    y0: Union[Sequence[float], dict], methods: Sequence[str], rtols: Sequence[float],
    steps: Sequence[int], eta: float, reference: Optional[Sequence[float]], stiff: bool,
    budget: float,
) -> list[dict]: ...

SCIPY_METHODS: dict[str, str]
