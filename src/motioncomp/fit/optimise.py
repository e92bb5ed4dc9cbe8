"""Minimise a fitting objective over composition weights under an evaluation budget.

- ``blend`` with 2 denoisers: bounded Brent (``scipy.optimize.minimize_scalar``) on w in [0, 1],
  weights (w, 1 - w); the objective is smooth in w under common random numbers, so golden-section
  steps with parabolic interpolation converge in about 10-15 evaluations.
- ``blend`` with 3 or more: Nelder-Mead on logits z in [-Z, Z]^(n-1), weights softmax(0, z),
  started at equal weights with a simplex of unit steps.
- ``product``: weights taken as given, each in [0, PRODUCT_MAX]; Brent for 1 denoiser,
  Nelder-Mead from all-ones otherwise.

Every evaluation counts against ``budget``; the answer is the best evaluation made.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np
from scipy.optimize import minimize, minimize_scalar

from motioncomp.runtime.errors import MotioncompError
from motioncomp.sampling.composition import MODES

Z = 6.0  # logit bound: softmax weights down to about e^-6 of the largest
PRODUCT_MAX = 2.0
DEFAULT_BUDGET = 30


@dataclass
class FitResult:
    """The best weights found, their objective value, the method and every evaluation (weights, value)."""

    weights: list[float]
    value: float
    method: str
    trace: list[dict] = field(default_factory=list)

    @property
    def evaluations(self) -> int:
        """How many times the objective was evaluated."""
        return len(self.trace)


class _Spent(Exception):
    """Raised inside the optimiser when the budget is used up."""


def check_budget(budget: int) -> int:
    """``budget`` as an int, or a one-line error when it is not a positive number of evaluations."""
    if not isinstance(budget, (int, np.integer)) or isinstance(budget, bool) or budget <= 0:
        raise MotioncompError(f"--budget must be a positive number of evaluations, got {budget}")
    return int(budget)


def _softmax(z: Sequence[float]) -> list[float]:
    e = np.exp(np.concatenate([[0.0], np.asarray(z, dtype=np.float64)]))
    return list(e / e.sum())


def fit_weights(objective: Callable[[list[float]], float], n: int, mode: str = "blend",
                budget: int = DEFAULT_BUDGET, xatol: float = 0.005) -> FitResult:
    """The weights of ``n`` denoisers that minimise ``objective(weights)``, in at most ``budget`` evaluations.

    ``xatol`` is Brent's tolerance on w (and Nelder-Mead's on its parameters). See the module docstring
    for the method of each case.
    """
    budget = check_budget(budget)
    if mode not in MODES:
        raise MotioncompError(f"unknown composition mode '{mode}' (valid: {', '.join(MODES)})")
    if n < 1:
        raise MotioncompError("nothing to fit: give at least one policy")
    trace: list[dict] = []

    def f(weights: list[float]) -> float:
        if len(trace) >= budget:
            raise _Spent
        value = float(objective(weights))
        trace.append({"weights": [float(w) for w in weights], "value": value})
        return value

    if mode == "blend" and n == 1:
        method, run = "single policy", lambda: f([1.0])
    elif mode == "blend" and n == 2:
        method = "bounded Brent on w in [0, 1]"
        run = lambda: minimize_scalar(lambda w: f([w, 1.0 - w]), bounds=(0.0, 1.0), method="bounded",  # noqa: E731
                                      options={"xatol": xatol, "maxiter": budget})
    elif mode == "blend":
        method = f"Nelder-Mead on softmax logits in [-{Z:g}, {Z:g}]^{n - 1}"
        simplex = np.vstack([np.zeros(n - 1), np.eye(n - 1)])
        run = lambda: minimize(lambda z: f(_softmax(z)), np.zeros(n - 1), method="Nelder-Mead",  # noqa: E731
                               bounds=[(-Z, Z)] * (n - 1), options={"initial_simplex": simplex,
                                                                    "maxfev": budget, "xatol": xatol})
    elif n == 1:
        method = f"bounded Brent on w in [0, {PRODUCT_MAX:g}]"
        run = lambda: minimize_scalar(lambda w: f([w]), bounds=(0.0, PRODUCT_MAX), method="bounded",  # noqa: E731
                                      options={"xatol": xatol, "maxiter": budget})
    else:
        method = f"Nelder-Mead on w in [0, {PRODUCT_MAX:g}]^{n}"
        simplex = np.vstack([np.ones(n), np.ones(n) - 0.5 * np.eye(n)])
        run = lambda: minimize(lambda w: f(list(w)), np.ones(n), method="Nelder-Mead",  # noqa: E731
                               bounds=[(0.0, PRODUCT_MAX)] * n, options={"initial_simplex": simplex,
                                                                         "maxfev": budget, "xatol": xatol})
    try:
        run()
    except _Spent:
        pass
    best = min(trace, key=lambda e: e["value"])
    return FitResult(list(best["weights"]), best["value"], method, trace)
