"""The portable transcendental functions and hypot (world/portable.py) against the C library
and exact arithmetic, and the CMA-ES built on them (planners/population/cmaes.py) against
LAPACK's eigensolver and on the functions CMA-ES is known to solve."""

from __future__ import annotations

import math
import platform
import time
from decimal import Context, Decimal

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from numba import njit
from pymoo.core.callback import Callback
from pymoo.optimize import minimize

from test_metaheuristic import Sphere
from uavplan.planners.base import Termination, TerminationClock
from uavplan.planners.population.algorithms import CMAES, ClockTermination
from uavplan.planners.population.cmaes import (
    CovarianceAdaptation,
    StrategyConstants,
    jacobi_eigen,
    mirrored,
)
from uavplan.world.portable import (
    PortableArray,
    portable_exp,
    portable_hypot,
    portable_log,
    portable_normals,
    portable_power,
    scalar_hypot,
)


def _ulps(value: float, truth: float) -> float:
    return abs(value - truth) / math.ulp(truth) if truth else abs(value)


@settings(deadline=None, max_examples=300)
@given(st.one_of(st.floats(-745.0, 709.78), st.floats(708.0, 709.78)))
def test_exp_is_within_two_ulp_of_the_c_library(x: float) -> None:
    """(1 ulp measured against glibc; 2 leaves room for another C library's own error.)"""
    assert _ulps(portable_exp(x), math.exp(x)) <= 2.0


@settings(deadline=None, max_examples=300)
@given(st.floats(5e-324, 1.7e308))
def test_log_is_within_three_ulp_of_the_c_library(x: float) -> None:
    assert _ulps(portable_log(x), math.log(x)) <= 3.0


@settings(deadline=None, max_examples=300)
@given(st.floats(1e-3, 1e3), st.floats(-40.0, 40.0))
def test_power_is_within_its_stated_bound(x: float, y: float) -> None:
    truth = math.pow(x, y)
    assert _ulps(portable_power(x, y), truth) <= 2.0 * (1.0 + abs(y * math.log(x)))


@pytest.mark.parametrize(("x", "y", "expected"), [
    (-2.0, 3.0, -8.0), (-2.0, -2.0, 0.25), (0.0, -1.0, math.inf), (0.0, 0.5, 0.0),
    (5.0, 0.0, 1.0), (-8.0, 1 / 3, math.nan), (3.0, 21.0, 3.0**21),
    (1.0, math.inf, 1.0),
    (-1.0, -math.inf, 1.0), (1.0, math.nan, 1.0), (-math.inf, 0.5, math.inf),
    (-math.inf, 3.0, -math.inf), (-math.inf, -3.0, -0.0), (0.5, math.inf, 0.0),
    (2.0, -math.inf, 0.0), (2.0**20, -52.0, 2.0**-1040), (-(2.0**20), -51.0, -(2.0**-1020)),
    (math.nan, 0.0, 1.0), (2.0, 2000.0, math.inf), (-0.0, 3.0, -0.0), (-0.0, 0.5, 0.0)])
def test_power_follows_the_c_library_at_its_special_values(x, y, expected) -> None:
    value = portable_power(x, y)
    assert (math.isnan(value) and math.isnan(expected)) or value == expected
    try:
        truth = math.pow(x, y)  # the C library's pow, where Python does not raise instead
    except (OverflowError, ValueError):
        truth = expected
    assert (math.isnan(value) and math.isnan(truth)) or (
        value == truth and math.copysign(1, value) == math.copysign(1, truth))


def test_a_negative_base_keeps_the_sign_of_an_odd_exponent_beyond_squaring() -> None:
    for y in (65.0, 66.0, -67.0):
        value, truth = portable_power(-2.0, y), (-2.0) ** y
        assert math.copysign(1, value) == math.copysign(1, truth)
        assert _ulps(value, truth) <= 2.0 * (1.0 + abs(y * math.log(2.0)))


def test_exp_and_log_at_the_edges() -> None:
    assert portable_exp(710.0) == math.inf and portable_exp(-746.0) == 0.0
    assert portable_exp(-745.0) == math.exp(-745.0)  # the smallest subnormal
    assert portable_log(0.0) == -math.inf and math.isnan(portable_log(-1.0))
    assert portable_log(5e-324) == math.log(5e-324) and portable_log(1.0) == 0.0


def _exact_hypot(x: float, y: float) -> float:
    """√(x² + y²) to 60 digits, then to the nearest double."""
    context = Context(prec=60)
    return float(context.sqrt(context.add(context.multiply(Decimal(x), Decimal(x)),
                                          context.multiply(Decimal(y), Decimal(y)))))


_ANY_SIZE = st.floats(-1.7e308, 1.7e308, allow_nan=False, allow_infinity=False)


@settings(deadline=None, max_examples=500)
@given(_ANY_SIZE, _ANY_SIZE)
def test_hypot_is_within_an_ulp_of_the_exact_value(x: float, y: float) -> None:
    truth = _exact_hypot(x, y)
    value = scalar_hypot(x, y)
    assert value == truth or abs(value - truth) <= math.ulp(truth)
    assert scalar_hypot(y, -x) == value  # symmetric, and blind to signs


@settings(deadline=None, max_examples=300)
@given(st.floats(1e-300, 1e300), st.floats(1e-300, 1e300), st.integers(-300, 300))
def test_hypot_scales_exactly_by_powers_of_two(x: float, y: float, k: int) -> None:
    value = scalar_hypot(x, y)
    if math.log2(min(x, y)) + k > -1000 and math.log2(value) + k < 1000:
        assert scalar_hypot(math.ldexp(x, k), math.ldexp(y, k)) == math.ldexp(value, k)
    assert max(x, y) <= value <= x + y


@pytest.mark.parametrize(("x", "y", "bits"), [
    (0.1, 0.2, "0x1.c9f25c5bfeddap-3"), (3e-160, 1e-160, "0x1.1c894a6a87fdfp-530"),
    (1e300, 7e299, "0x1.d29d16afeaf95p+996"), (5e-324, 5e-324, "0x0.0000000000001p-1022"),
    (0.7071067811865476, 0.7071067811865475, "0x1.0000000000000p+0"),
    (2.5, 1e-17, "0x1.4000000000000p+1"), (3.0, -4.0, "0x1.4000000000000p+2"),
    (0.0, -0.0, "0x0.0p+0"), (1.7976931348623157e308, 1.0, "0x1.fffffffffffffp+1023"),
    # where the correction changes the rounded root (√ of the rounded x² + y² is 1 ulp off) …
    (1.3167991554874137, 83.746908209646, "0x1.4f076f272416ep+6"),
    (99.56448355104628, 47.026350752244795, "0x1.b87246c9e5cadp+6"),
    # … and where the variant with FMA (√ of a fused x² + y²) rounds the other way
    (89.5448239414126, 22.73185251609081, "0x1.718a600a980f7p+6")])
def test_hypot_gives_these_bits_on_every_machine(x: float, y: float, bits: str) -> None:
    assert scalar_hypot(x, y).hex() == bits


def test_hypot_is_correctly_rounded_almost_always() -> None:
    """The correction is what makes it so: the plain √(x² + y²) is correctly rounded for
    about 82 % of such pairs."""
    x, y = np.random.default_rng(11).uniform(-100.0, 100.0, (2, 2_000))
    exact = [_exact_hypot(float(a), float(b)) for a, b in zip(x, y, strict=True)]
    assert np.mean(portable_hypot(x, y) == np.array(exact)) >= 0.98


def test_hypot_is_compiled_without_fused_or_fast_arithmetic() -> None:
    """Same bits everywhere needs every product rounded on its own: no FMA contraction and no
    fast-math flags in the compiled code."""
    fresh = njit(cache=False)(scalar_hypot.py_func)  # the cached copy cannot be inspected
    fresh(3.0, 4.0)
    ir = fresh.inspect_llvm(fresh.signatures[0])
    assert "fmul double" in ir and "llvm.sqrt" in ir
    for flag in (" fast ", " contract ", "llvm.fma", "llvm.fmuladd", " reassoc "):
        assert flag not in ir


def test_hypot_at_infinities_and_nans() -> None:
    assert scalar_hypot(math.inf, math.nan) == math.inf == scalar_hypot(math.nan, -math.inf)
    assert math.isnan(scalar_hypot(math.nan, 1.0)) and math.isnan(scalar_hypot(0.0, math.nan))
    assert scalar_hypot(1e308, 1e308) == 1.4142135623730951e308


@pytest.mark.skipif(platform.system() != "Linux" or platform.machine() != "x86_64"
                    or platform.libc_ver()[0] != "glibc"
                    or tuple(map(int, platform.libc_ver()[1].split(".")[:2])) < (2, 35),
                    reason="the same algorithm as the C library's hypot only in glibc >= 2.35 "
                           "on x86-64")
def test_hypot_has_the_bits_of_this_c_librarys_hypot() -> None:
    """Where glibc is built without FMA (as for baseline x86-64, Debian's and Ubuntu's), its
    hypot is this algorithm. The C library's as compiled code calls it; Python's math.hypot
    is CPython's own."""
    c_hypot = njit(lambda x, y: math.hypot(x, y))
    if c_hypot(89.5448239414126, 22.73185251609081).hex() != "0x1.718a600a980f7p+6":
        pytest.skip("this glibc's hypot is its variant with FMA")
    rng = np.random.default_rng(7)
    exponents = rng.integers(-1074, 1024, (2, 20_000))
    x, y = np.ldexp(rng.uniform(0.5, 1.0, (2, 20_000)), exponents)
    near = rng.uniform(-100.0, 100.0, (2, 20_000))
    for a, b in ((x, y), (x, x * rng.uniform(0.5, 2.0, x.size)), (near[0], near[1])):
        ours = portable_hypot(a, b)
        assert [v.hex() for v in ours] == [c_hypot(p, q).hex() for p, q in zip(a, b, strict=True)]


def test_a_portable_array_computes_portably_through_numpy_functions() -> None:
    x = np.linspace(0.1, 3.0, 7).view(PortableArray)
    chosen = np.where(x > 1.0, x, 2.0 * x)  # numpy functions keep the type …
    assert isinstance(chosen, PortableArray)
    np.testing.assert_array_equal(np.asarray(np.power(chosen, 2.5)),
                                  portable_power(np.asarray(chosen), 2.5))
    np.testing.assert_array_equal(np.asarray(x ** 1.7), portable_power(np.asarray(x), 1.7))
    out = np.empty(7)
    np.exp(x, out=out)
    np.testing.assert_array_equal(out, portable_exp(np.asarray(x)))
    np.testing.assert_array_equal(np.asarray(np.hypot(x, 2.0)), portable_hypot(np.asarray(x), 2.0))
    with pytest.raises(TypeError, match="sin has no portable form"):
        np.sin(x)  # … and a transcendental without a portable form is refused …
    with pytest.raises(TypeError, match="matmul has no portable form"):
        _ = x @ x  # … as are BLAS's products
    with pytest.raises(TypeError, match="dot has no portable form"):
        np.dot(x, x)


def test_normals_are_standard_and_reproducible() -> None:
    from scipy import stats

    drawn = portable_normals(np.random.default_rng(4), 100_001)
    assert drawn.shape == (100_001,)
    assert stats.kstest(drawn, "norm").pvalue > 0.01
    np.testing.assert_array_equal(drawn, portable_normals(np.random.default_rng(4), 100_001))


#: Entries of the matrices Jacobi is checked on: 0 or at least 1e-100 in size (LAPACK's
#: eigenvalues-only driver returned ±3.098 for a matrix whose eigenvalues are ±3 once its
#: other entries were 1e-161; the driver with vectors, used below, gives ±3).
_ENTRIES = st.floats(-10.0, 10.0).filter(lambda v: v == 0.0 or abs(v) >= 1e-100)


@settings(deadline=None, max_examples=60)
@given(arrays(np.float64, st.tuples(st.integers(1, 12), st.integers(1, 12)),
              elements=_ENTRIES))
def test_jacobi_agrees_with_lapack(raw: np.ndarray) -> None:
    n = min(raw.shape)
    matrix = raw[:n, :n] + raw[:n, :n].T
    values, vectors = jacobi_eigen(matrix)
    scale = max(1.0, float(np.abs(matrix).max()))
    np.testing.assert_allclose(np.sort(values), np.linalg.eigh(matrix)[0], atol=1e-12 * scale)
    np.testing.assert_allclose(vectors.T @ vectors, np.eye(n), atol=1e-12)
    np.testing.assert_allclose(vectors @ np.diag(values) @ vectors.T, matrix,
                               atol=1e-11 * scale)


@settings(deadline=None, max_examples=200)
@given(arrays(np.float64, 5, elements=st.floats(-1e6, 1e6)))
def test_mirroring_folds_into_the_cube_and_keeps_it(points: np.ndarray) -> None:
    folded = mirrored(points)
    assert ((folded >= 0.0) & (folded <= 1.0)).all()
    inside = (points >= 0.0) & (points <= 1.0)
    np.testing.assert_array_equal(folded[inside], points[inside])
    np.testing.assert_allclose(mirrored(-points), folded, atol=1e-9)  # reflected at 0


def test_the_default_constants_are_the_tutorials() -> None:
    """Hansen's tutorial, n = 10 with its default λ = 4 + ⌊3 ln n⌋ = 10, worked by hand from
    its Table 1: μ = 5 weights, w_1 = 1.7047/3.7362 = 0.45627, μ_eff = 3.1673,
    c_σ = 5.1673/18.1673 = 0.28443, d_σ = 1.28443, c_c = 4.3167/14.6335 = 0.29499,
    c_1 = 2/130.857 = 0.015284, c_μ = 2.9661/147.167 = 0.020154, χ_n = 3.08473."""
    c = StrategyConstants.defaults(10, 10)
    assert c.weights.size == 5 and math.isclose(c.weights.sum(), 1.0)
    assert c.weights[0] == pytest.approx(0.45627, abs=1e-5)
    assert c.mu_eff == pytest.approx(3.1673, abs=1e-4)
    assert c.c_sigma == pytest.approx(0.28443, abs=1e-5)
    assert c.d_sigma == pytest.approx(1.28443, abs=1e-5)
    assert c.c_c == pytest.approx(0.29499, abs=1e-5)
    assert c.c_1 == pytest.approx(0.015284, abs=1e-6)
    assert c.c_mu == pytest.approx(0.020154, abs=1e-6)
    assert c.chi_n == pytest.approx(3.08473, abs=1e-5)


def _minimise(function, n: int, generations: int, seed: int = 1) -> tuple[float, float]:
    strategy = CovarianceAdaptation(np.full(n, 0.8), 0.3, 10, np.random.default_rng(seed))
    best = math.inf
    for _ in range(generations):
        points = strategy.ask()
        values = np.array([function(x) for x in points])
        strategy.tell(values)
        best = min(best, float(values.min()))
    return best, strategy.sigma


def _ellipsoid(x: np.ndarray) -> float:
    """A rotated ellipsoid of condition 10⁶: solvable only by learning the covariance."""
    rotated = np.array([x[:i + 1].sum() for i in range(x.size)]) - np.arange(1, x.size + 1) * 0.2
    return float((10.0 ** (6 * np.arange(x.size) / (x.size - 1)) * rotated ** 2).sum())


@pytest.mark.parametrize(("function", "n", "generations", "target"), [
    (lambda x: float(((x - 0.3) ** 2).sum()), 8, 300, 1e-14),
    (lambda x: float(100 * ((x[1:] - x[:-1] ** 2) ** 2).sum() + ((1 - x[:-1]) ** 2).sum()),
     5, 700, 1e-10),
    (_ellipsoid, 6, 900, 1e-10),
])
def test_cma_es_solves_the_classic_functions(function, n, generations, target) -> None:
    best, sigma = _minimise(function, n, generations)
    assert best < target
    assert sigma < 1e-3  # converged, not lucky


def test_a_seed_gives_the_same_run() -> None:
    assert _minimise(_ellipsoid, 6, 50, seed=3) == _minimise(_ellipsoid, 6, 50, seed=3)
    assert _minimise(_ellipsoid, 6, 50, seed=3) != _minimise(_ellipsoid, 6, 50, seed=4)


@pytest.mark.parametrize("restarts", [0, 2])
def test_a_converged_run_restarts_with_twice_the_population(restarts: int) -> None:
    """IPOP: each restart doubles λ; after the last, the run ends and the clock says
    ``converged``; the optimum is the best candidate of every generation."""
    stop = TerminationClock(Termination(), time.perf_counter())
    best_each: list[float] = []

    class Record(Callback):
        def notify(self, algorithm) -> None:
            best_each.append(float(algorithm.pop.get("F").min()))

    result = minimize(Sphere(), CMAES(pop_size=6, sigma=0.3, restarts=restarts),
                      ClockTermination(stop, 5000), seed=2, callback=Record(), verbose=False,
                      copy_termination=False)
    algorithm = result.algorithm
    assert algorithm.converged and stop.reason == "converged" and algorithm.n_gen < 5000
    assert algorithm.strategy.constants.popsize == 6 * 2**restarts
    np.testing.assert_allclose(result.X, 1.5, atol=1e-6)
    assert float(result.F[0]) == min(best_each)


def test_the_portable_operators_take_the_portable_power(monkeypatch) -> None:
    """pymoo's SBX and polynomial mutation, handed a PortableArray, reach the portable
    ``power`` (a fallback to numpy's would be invisible on one CPU)."""

    from uavplan.planners.population.algorithms import PortablePM, PortableSBX
    from uavplan.world import portable

    calls = []
    original = portable._PORTABLE[np.power]
    monkeypatch.setitem(portable._PORTABLE, np.power,
                        lambda *a: calls.append(1) or original(*a))
    rng = np.random.default_rng(0)
    parents = rng.uniform(-5, 5, (2, 8, 4))
    PortableSBX(prob_var=1.0)._do(Sphere(), parents, random_state=rng)
    crossed = len(calls)
    PortablePM(prob=1.0)._do(Sphere(), parents[0], random_state=rng)
    assert crossed > 0 and len(calls) > crossed


def test_the_portable_swarm_draws_what_pymoos_draws() -> None:
    """PortablePSO changes only how w and the best particle's mutation are computed: on the
    same seed its swarm stays within rounding of pymoo's PSO and uses the same random
    draws."""
    from pymoo.algorithms.soo.nonconvex.pso import PSO

    from uavplan.planners.population.algorithms import PortablePSO

    runs = [minimize(Sphere(), algorithm(pop_size=12), ("n_gen", 15), seed=4, verbose=False)
            for algorithm in (PSO, PortablePSO)]
    ours, theirs = (run.algorithm for run in runs)
    np.testing.assert_allclose(ours.pop.get("X"), theirs.pop.get("X"), rtol=1e-9, atol=1e-12)
    assert ours.random_state.random() == theirs.random_state.random()
