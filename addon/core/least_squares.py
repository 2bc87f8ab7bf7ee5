"""A bounded least-squares solver, numpy only: projected Levenberg-Marquardt (Marquardt's
diagonal scaling, steps clipped to the bounds, the Jacobian by forward differences)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Forward-difference step in the fitted coordinates (float64: about sqrt(machine eps)).
DIFFERENCE_STEP = 1e-7
#: Levenberg-Marquardt stops when a step lowers the cost by less than this fraction.
RELATIVE_DECREASE = 1e-9
#: Levenberg-Marquardt's default limit on iterations (steps tried from one point).
MAX_ITERATIONS = 60


@dataclass
class LMResult:
    """x (p,) where the solver stopped; cost |r(x)|^2 there and start_cost at x0 (clipped
    to the bounds); the iterations taken and the parameter vectors r was evaluated at."""

    x: np.ndarray
    cost: float
    start_cost: float
    iterations: int
    evaluations: int


#: OpenBLAS runs a product of m x n x k at most this on one thread (interface/gemm.c:
#: SMP_THRESHOLD_MIN 65536 x GEMM_MULTITHREAD_THRESHOLD 4); above it on its pool, whose
#: threads spin for cores: on this shared 2-core machine one 19 x 27930 Gram product took
#: 0.9 ms alone and 5-110 ms with the other core busy, against 0.6 ms in blocks below it
_BLAS_ONE_THREAD = 262144


def _normal_equations(JT, r):
    """(J^T r, J^T J) of the Jacobian's transpose JT (p, m) and the residuals r (m,), summed
    over blocks of samples small enough for BLAS to stay on the calling thread."""
    p, m = JT.shape
    block = max(64, _BLAS_ONE_THREAD // max(p * p, 1))
    g, A = np.zeros(p), np.zeros((p, p))
    for start in range(0, m, block):
        part = JT[:, start:start + block]
        g += part @ r[start:start + block]
        A += part @ part.T
    return g, A


def levenberg_marquardt(residuals, x0, lower, upper, *, jacobian=None,
                        max_iterations: int = MAX_ITERATIONS, step: float = DIFFERENCE_STEP,
                        relative_decrease: float = RELATIVE_DECREASE, inert=None) -> LMResult:
    """Minimise |r(x)|^2 within lower <= x <= upper (projected, damped Gauss-Newton).

    residuals : r(X) for X (k, p) parameter vectors -> (k, m) residuals (evaluated in one
        call, so the forward-difference Jacobian is one call of p + 1 vectors).
    jacobian : optional J(x) -> (m, p); by forward differences otherwise (stepping inward
        at an upper bound).
    inert : optional (p,) bool, coordinates r does not depend on: their column of the
        differences is 0 without evaluating r (what evaluating would give, exactly).
    Every accepted step lowers the cost, so the result is never worse than x0 (clipped).
    """
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    x = np.clip(np.asarray(x0, float), lower, upper)
    p = x.size
    r = residuals(x[None])[0]
    evaluations = 1
    cost = start_cost = float(r @ r)
    damping = 1e-3
    iteration = 0
    for iteration in range(1, max_iterations + 1):
        if p == 0 or cost == 0.0:
            break
        if jacobian is not None:
            JT = np.ascontiguousarray(np.asarray(jacobian(x), float).T)
        else:
            h = step * np.maximum(1.0, np.abs(x))
            h = np.where(x + h > upper, -h, h)
            active = np.ones(p, bool) if inert is None else ~np.asarray(inert, bool)
            JT = np.zeros((p, r.size))  # the Jacobian's transpose, C-contiguous: numpy 2's
            # matmul of a transposed (F-ordered) operand takes a loop 40x slower than BLAS
            if active.any():
                probes = (x[None] + np.diag(h))[active]
                JT[active] = (residuals(probes) - r[None]) / h[active, None]
            evaluations += int(active.sum())
        g, A = _normal_equations(JT, r)
        # a coordinate held at a bound by a gradient pushing it out does not move
        held = ((x <= lower) & (g > 0)) | ((x >= upper) & (g < 0))
        moving = ~held & (np.diag(A) > 0)
        if not moving.any():
            break
        Am, gm = A[np.ix_(moving, moving)], g[moving]
        scale = np.diag(Am).copy()
        accepted = False
        for _ in range(12):
            try:
                delta = np.linalg.solve(Am + damping * np.diag(scale), -gm)
            except np.linalg.LinAlgError:
                damping *= 10.0
                continue
            trial = x.copy()
            trial[moving] += delta
            trial = np.clip(trial, lower, upper)
            r_trial = residuals(trial[None])[0]
            evaluations += 1
            cost_trial = float(r_trial @ r_trial)
            if np.isfinite(cost_trial) and cost_trial < cost:
                decrease = (cost - cost_trial) / cost
                x, r, cost = trial, r_trial, cost_trial
                damping = max(damping / 3.0, 1e-12)
                accepted = True
                break
            damping *= 4.0
        if not accepted or decrease < relative_decrease:
            break
    return LMResult(x, cost, start_cost, iteration, evaluations)
