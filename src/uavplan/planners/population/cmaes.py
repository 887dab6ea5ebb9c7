"""CMA-ES whose every step is the same on every machine.

The (μ/μ_w, λ)-CMA-ES of Hansen's tutorial ("The CMA Evolution Strategy: A Tutorial", 2016,
Appendix A, with positive recombination weights): λ candidates x_k = m + σ B D z_k with
z_k ~ N(0, I); the mean moves to the weighted mean of the μ = ⌊λ/2⌋ best; the evolution paths
p_σ and p_c, the step size σ (cumulative step-size adaptation) and the covariance C = B D² Bᵀ
(rank-one and rank-μ updates) follow the tutorial's default constants.

Why not the ``cma`` package: it takes numpy's ``exp``, ``log`` and ``power`` and LAPACK's
eigensolver, whose last bits depend on the CPU's SIMD paths and on OpenBLAS's kernel for it,
so one seed followed another trajectory on another machine. Here every operation is an IEEE
one in a fixed order: the matrix products and the Jacobi eigendecomposition are compiled
loops, the normal variates and ``exp``/``log`` are :mod:`uavplan.world.portable`'s.

The strategy works on the unit cube [0, 1]^n; a candidate outside it is folded back by
:func:`mirrored` (the distribution lives on the unbounded genotypes, the evaluated point is
their mirror image, as in pycma's boundary transformations).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from uavplan.jit import njit
from uavplan.world.portable import portable_exp, portable_log, portable_normals

__all__ = ["CovarianceAdaptation", "StrategyConstants", "jacobi_eigen", "mirrored"]

#: A run has converged when σ times the largest standard deviation of C is below this …
TOLX = 1e-11
#: … or the best values of the last generations and the current ones span less than this …
TOLFUN = 1e-11
#: … or C's condition number exceeds this.
MAX_CONDITION = 1e14
#: Jacobi sweeps at most (it converges quadratically: a handful suffice).
MAX_SWEEPS = 60


@dataclass(frozen=True)
class StrategyConstants:
    """The tutorial's default strategy parameters for dimension n and population λ."""

    popsize: int
    weights: np.ndarray
    mu_eff: float
    c_sigma: float
    d_sigma: float
    c_c: float
    c_1: float
    c_mu: float
    chi_n: float

    @classmethod
    def defaults(cls, n: int, popsize: int) -> StrategyConstants:
        """w_i ∝ ln((λ + 1)/2) − ln i for the μ = ⌊λ/2⌋ best, μ_eff = 1/Σw²; c_σ, d_σ, c_c,
        c_1, c_μ as in the tutorial's Table 1; χ_n ≈ E‖N(0, I)‖."""
        mu = popsize // 2
        raw = portable_log((popsize + 1) / 2) - np.asarray(
            portable_log(np.arange(1, mu + 1, dtype=float)))
        weights = raw / raw.sum()
        mu_eff = 1.0 / float((weights * weights).sum())
        c_sigma = (mu_eff + 2) / (n + mu_eff + 5)
        d_sigma = 1 + 2 * max(0.0, math.sqrt((mu_eff - 1) / (n + 1)) - 1) + c_sigma
        c_c = (4 + mu_eff / n) / (n + 4 + 2 * mu_eff / n)
        c_1 = 2 / ((n + 1.3) * (n + 1.3) + mu_eff)
        c_mu = min(1 - c_1, 2 * (mu_eff - 2 + 1 / mu_eff) / ((n + 2) * (n + 2) + mu_eff))
        chi_n = math.sqrt(n) * (1 - 1 / (4 * n) + 1 / (21 * n * n))
        return cls(popsize, weights, mu_eff, c_sigma, d_sigma, c_c, c_1, c_mu, chi_n)


def mirrored(genotypes: np.ndarray) -> np.ndarray:
    """Fold points into [0, 1]^n by reflection at the faces (period 2): the identity inside
    the cube, continuous everywhere."""
    folded = np.mod(genotypes, 2.0)
    return np.where(folded > 1.0, 2.0 - folded, folded)


@njit(cache=True, nogil=True)
def _sample(mean: np.ndarray, sigma: float, basis: np.ndarray, scales: np.ndarray,
            normals: np.ndarray, steps: np.ndarray, points: np.ndarray) -> None:
    """steps_k = B (D ∘ z_k) and points_k = m + σ steps_k, every sum in index order."""
    count, n = normals.shape
    for k in range(count):
        for i in range(n):
            total = 0.0
            for j in range(n):
                total += basis[i, j] * (scales[j] * normals[k, j])
            steps[k, i] = total
            points[k, i] = mean[i] + sigma * total


@njit(cache=True, nogil=True)
def _weighted_step(steps: np.ndarray, chosen: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """y_w = Σ_i w_i steps_{chosen_i}."""
    out = np.zeros(steps.shape[1])
    for rank in range(chosen.size):
        for i in range(steps.shape[1]):
            out[i] += weights[rank] * steps[chosen[rank], i]
    return out


@njit(cache=True, nogil=True)
def _whitened(basis: np.ndarray, scales: np.ndarray, vector: np.ndarray) -> np.ndarray:
    """C^(−1/2) v = B D⁻¹ Bᵀ v."""
    n = vector.size
    inner = np.zeros(n)
    for j in range(n):
        for i in range(n):
            inner[j] += basis[i, j] * vector[i]
        inner[j] /= scales[j]
    out = np.zeros(n)
    for i in range(n):
        for j in range(n):
            out[i] += basis[i, j] * inner[j]
    return out


@njit(cache=True, nogil=True)
def _adapt_covariance(cov: np.ndarray, keep: float, c_1: float, path: np.ndarray, c_mu: float,
                      weights: np.ndarray, steps: np.ndarray, chosen: np.ndarray) -> None:
    """C ← keep C + c_1 p_c p_cᵀ + c_μ Σ w_i y_i y_iᵀ in place, the lower triangle computed
    and mirrored so that C stays exactly symmetric."""
    n = path.size
    for i in range(n):
        for j in range(i + 1):
            rank_mu = 0.0
            for rank in range(chosen.size):
                step = steps[chosen[rank]]
                rank_mu += weights[rank] * step[i] * step[j]
            value = keep * cov[i, j] + c_1 * path[i] * path[j] + c_mu * rank_mu
            cov[i, j] = value
            cov[j, i] = value


@njit(cache=True, nogil=True)
def jacobi_eigen(matrix: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The eigenvalues and eigenvectors (columns) of a symmetric matrix by cyclic Jacobi
    rotations (Golub and Van Loan, §8.5): only additions, multiplications, divisions and
    square roots, so the same bits on every machine, unlike LAPACK's kernels."""
    n = matrix.shape[0]
    a = matrix.copy()
    vectors = np.eye(n)
    for _ in range(MAX_SWEEPS):
        off = 0.0
        diagonal = 0.0
        for p in range(n):
            diagonal += a[p, p] * a[p, p]
            for q in range(p + 1, n):
                off += a[p, q] * a[p, q]
        if off <= 1e-32 * diagonal or off == 0.0:
            break
        for p in range(n - 1):
            for q in range(p + 1, n):
                if a[p, q] == 0.0:
                    continue
                theta = (a[q, q] - a[p, p]) / (2.0 * a[p, q])
                if abs(theta) > 1e150:
                    t = 0.5 / theta
                else:
                    t = 1.0 / (abs(theta) + math.sqrt(theta * theta + 1.0))
                    if theta < 0.0:
                        t = -t
                c = 1.0 / math.sqrt(t * t + 1.0)
                s = t * c
                for k in range(n):
                    akp = a[k, p]
                    akq = a[k, q]
                    a[k, p] = c * akp - s * akq
                    a[k, q] = s * akp + c * akq
                for k in range(n):
                    apk = a[p, k]
                    aqk = a[q, k]
                    a[p, k] = c * apk - s * aqk
                    a[q, k] = s * apk + c * aqk
                for k in range(n):
                    vkp = vectors[k, p]
                    vkq = vectors[k, q]
                    vectors[k, p] = c * vkp - s * vkq
                    vectors[k, q] = s * vkp + c * vkq
    values = np.empty(n)
    for p in range(n):
        values[p] = a[p, p]
    return values, vectors


class CovarianceAdaptation:
    """One run of the strategy from ``mean`` (in the unit cube) with step size ``sigma`` and
    λ = ``popsize``: :meth:`ask` for the generation's genotypes, :meth:`tell` their values
    (lower is better), :meth:`converged` when it has stopped making progress."""

    def __init__(self, mean: np.ndarray, sigma: float, popsize: int,
                 rng: np.random.Generator) -> None:
        n = len(mean)
        self.constants = StrategyConstants.defaults(n, popsize)
        self.rng = rng
        self.mean = np.array(mean, dtype=float)
        self.sigma = float(sigma)
        self.cov = np.eye(n)
        self.p_sigma = np.zeros(n)
        self.p_c = np.zeros(n)
        self.generation = 0
        # B = D = I, found by the decomposition so that its kernel loads with the planner's
        # kernels and never inside a time limit
        self._decompose()
        #: (1 − c_σ)^(2g), by repeated multiplication (no ``pow``).
        self._path_decay = 1.0
        self._steps = np.zeros((popsize, n))
        c = self.constants
        #: Generations between eigendecompositions (the tutorial's lazy update).
        self._eigen_gap = popsize / ((c.c_1 + c.c_mu) * n * 10)
        self._best = deque(maxlen=10 + math.ceil(30 * n / popsize))
        self._spread = math.inf

    def ask(self) -> np.ndarray:
        """The generation's λ genotypes (rows), drawn around the mean."""
        n = self.mean.size
        popsize = self.constants.popsize
        normals = portable_normals(self.rng, popsize * n).reshape(popsize, n)
        points = np.empty((popsize, n))
        _sample(self.mean, self.sigma, self.basis, self.scales, normals, self._steps, points)
        return points

    def tell(self, values: np.ndarray) -> None:
        """Update the mean, the paths, C and σ from the values of :meth:`ask`'s genotypes
        (ties ranked by index)."""
        c = self.constants
        n = self.mean.size
        values = np.asarray(values, dtype=float)
        chosen = np.argsort(values, kind="stable")[:c.weights.size]
        step = _weighted_step(self._steps, chosen, c.weights)
        self.mean = self.mean + self.sigma * step
        self.p_sigma = ((1 - c.c_sigma) * self.p_sigma
                        + math.sqrt(c.c_sigma * (2 - c.c_sigma) * c.mu_eff)
                        * _whitened(self.basis, self.scales, step))
        self.generation += 1
        self._path_decay *= (1 - c.c_sigma) * (1 - c.c_sigma)
        length = math.sqrt(float((self.p_sigma * self.p_sigma).sum()))
        held = length / math.sqrt(1 - self._path_decay) < (1.4 + 2 / (n + 1)) * c.chi_n
        self.p_c = ((1 - c.c_c) * self.p_c
                    + float(held) * math.sqrt(c.c_c * (2 - c.c_c) * c.mu_eff) * step)
        keep = 1 - c.c_1 - c.c_mu + (1 - float(held)) * c.c_1 * c.c_c * (2 - c.c_c)
        _adapt_covariance(self.cov, keep, c.c_1, self.p_c, c.c_mu, c.weights, self._steps,
                          chosen)
        self.sigma *= float(portable_exp(c.c_sigma / c.d_sigma * (length / c.chi_n - 1)))
        if self.generation - self._eigen_generation > self._eigen_gap:
            self._decompose()
        best = float(values[chosen[0]])
        self._best.append(best)
        self._spread = float(values.max()) - best

    def _decompose(self) -> None:
        """B and D from C = B D² Bᵀ (eigenvalues under the largest's 10⁻²⁰ held there)."""
        values, self.basis = jacobi_eigen(self.cov)
        self.scales = np.sqrt(np.maximum(values, float(np.max(values)) * 1e-20))
        self._eigen_generation = self.generation

    def converged(self) -> bool:
        """True when σ has collapsed (TOLX), the values have flattened (TOLFUN over the last
        10 + ⌈30 n/λ⌉ generations) or C has become ill-conditioned (MAX_CONDITION)."""
        spread_x = self.sigma * math.sqrt(float(np.max(np.diagonal(self.cov))))
        ratio = float(np.max(self.scales)) / float(np.min(self.scales))
        condition = ratio * ratio
        flat = (len(self._best) == self._best.maxlen
                and max(max(self._best) - min(self._best), self._spread) < TOLFUN)
        return spread_x < TOLX or flat or condition > MAX_CONDITION
