"""The bounded least-squares solver: problems with known answers, its bounds (a start
outside them, differences that never step out), inert coordinates, an explicit Jacobian,
and that it never ends worse than its start."""

import numpy as np
import pytest

from addon.core.least_squares import levenberg_marquardt


def test_lm_rosenbrock_reaches_the_minimum():
    def residuals(X):
        x, y = X[:, 0], X[:, 1]
        return np.stack([10 * (y - x * x), 1 - x], axis=1)

    result = levenberg_marquardt(residuals, [-1.2, 1.0], [-5, -5], [5, 5],
                                 max_iterations=200)
    assert np.allclose(result.x, [1.0, 1.0], atol=1e-6)
    assert result.cost < 1e-12 < result.start_cost


def test_lm_exponential_decay_with_bounds():
    t = np.linspace(0, 4, 40)
    data = 2.5 * np.exp(-1.3 * t)

    def residuals(X):
        return X[:, :1] * np.exp(-X[:, 1:2] * t[None]) - data[None]

    result = levenberg_marquardt(residuals, [1.0, 0.1], [0, 0], [10, 10])
    assert np.allclose(result.x, [2.5, 1.3], rtol=1e-6)
    # the bound holds the answer when the truth is outside: a at most 2
    held = levenberg_marquardt(residuals, [1.0, 0.1], [0, 0], [2.0, 10])
    assert held.x[0] == 2.0 and held.cost < held.start_cost


def test_lm_never_ends_worse_than_its_start():
    def residuals(X):  # a bumpy cost: many local minima
        return np.stack([np.sin(5 * X[:, 0]) + 0.1 * X[:, 0]], axis=1)

    for x0 in np.linspace(-3, 3, 13):
        result = levenberg_marquardt(residuals, [x0], [-3], [3])
        assert result.cost <= result.start_cost


def test_a_linear_problem_with_many_samples_reaches_the_least_squares_answer():
    # 100 000 residuals, 3 unknowns: the normal equations are summed over several blocks
    rng = np.random.default_rng(7)
    A = rng.normal(size=(100_000, 3))
    b = A @ np.array([0.5, -2.0, 3.0]) + rng.normal(scale=0.01, size=100_000)
    best = np.linalg.lstsq(A, b, rcond=None)[0]
    result = levenberg_marquardt(lambda X: X @ A.T - b[None], [0, 0, 0], [-10] * 3, [10] * 3)
    np.testing.assert_allclose(result.x, best, rtol=1e-6)
    assert result.cost == pytest.approx(np.sum((A @ result.x - b) ** 2), rel=1e-12)
    assert result.start_cost == pytest.approx(np.sum(b ** 2), rel=1e-12)


def test_an_explicit_jacobian_is_used_instead_of_differences():
    A = np.array([[1.0, 0.0], [0.0, 2.0], [1.0, 1.0]])
    b = np.array([1.0, 2.0, 3.0])
    calls = []

    def residuals(X):
        calls.append(len(X))
        return X @ A.T - b[None]

    result = levenberg_marquardt(residuals, [0.0, 0.0], [-5, -5], [5, 5], jacobian=lambda x: A)
    np.testing.assert_allclose(result.x, np.linalg.lstsq(A, b, rcond=None)[0], atol=1e-9)
    assert set(calls) == {1}  # one vector at a time: no difference probes
    assert result.evaluations == len(calls)


def test_a_start_outside_the_bounds_is_clipped_and_the_answer_held_at_a_bound():
    result = levenberg_marquardt(lambda X: X - 2.0, [5.0], [0.0], [1.0])
    assert result.x.tolist() == [1.0]
    assert result.start_cost == 1.0 and result.cost == 1.0  # (1 - 2)^2 at the clipped start


def test_differences_step_inward_at_an_upper_bound():
    seen = []

    def residuals(X):
        seen.append(np.array(X))
        return X[:, :1] ** 2 - 0.25

    result = levenberg_marquardt(residuals, [1.0], [0.0], [1.0])
    assert np.concatenate(seen).max() == 1.0  # nothing evaluated beyond the bound
    assert abs(result.x[0] - 0.5) < 1e-6
    assert result.cost < 1e-12 < result.start_cost == (1.0 - 0.25) ** 2


def test_an_inert_coordinate_is_never_moved_nor_probed():
    seen = []

    def residuals(X):
        seen.append(np.array(X))
        return X[:, :1] - 3.0  # the second coordinate is not read

    result = levenberg_marquardt(residuals, [0.0, 0.7], [-5, -5], [5, 5], inert=[False, True])
    probes = np.concatenate(seen)
    assert np.all(probes[:, 1] == 0.7)
    assert abs(result.x[0] - 3.0) < 1e-6 and result.x[1] == 0.7
    # the first coordinate's difference is one evaluation per iteration, the second's none
    assert result.evaluations == len(probes)


def test_nothing_to_fit_returns_the_start():
    result = levenberg_marquardt(lambda X: np.full((len(X), 2), 3.0), np.zeros(0), [], [])
    assert result.x.size == 0 and result.cost == result.start_cost == 18.0
    assert result.evaluations == 1
