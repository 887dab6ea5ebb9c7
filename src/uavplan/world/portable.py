"""Transcendental functions, and ``hypot``, that give the same bits on every machine.

numpy's float64 ``exp``, ``log`` and ``power`` are SIMD kernels chosen at run time by CPU
(AVX2, AVX-512), and the C library's scalar ones have FMA variants chosen the same way; their
last bits differ between machines. An optimiser whose step size or operator goes through one
of them follows another trajectory on another CPU. The functions here use nothing but
additions, multiplications, divisions, ``frexp`` and ``ldexp`` in a fixed order, compiled
without fast-math, so they round identically on every IEEE-754 machine (docs/model.md, "Same
answer on every machine"). ``exp`` and ``log`` are within 2 ulp of the correctly rounded
value and ``power`` within 2 (1 + |y ln x|) ulp (tested against the C library), which is all
an optimiser needs; their point is to be the *same*. ``hypot`` (the lengths, clearances and
filters a cost or a decision is made of; eq. 9's samples compare squares and need none) is
Borges' corrected algorithm, which is also what the GNU C library computes on x86-64
from version 2.35: within an ulp of the exact value, and the same bits as that library, on
a machine whose C library has another ``hypot`` (macOS, musl, an older glibc) too.

:class:`PortableArray` is an ndarray whose ``exp``, ``log``, ``power`` and ``hypot`` are
these, so that a library operator written in numpy (pymoo's SBX crossover, its polynomial
mutation) runs portably when handed one; any other transcendental ufunc on it is refused
rather than left to the CPU.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from uavplan.jit import njit, step_kernel

__all__ = ["PortableArray", "portable_exp", "portable_hypot", "portable_log", "portable_normals",
           "portable_power", "scalar_hypot", "scalar_power", "whole_power"]

#: ln 2 split so that k · LN2_HI is exact for |k| < 2¹¹ (Cody and Waite's reduction).
LN2_HI = 6.93147180369123816490e-01
LN2_LO = 1.90821492927058770002e-10
INV_LN2 = 1.44269504088896338700e00
#: Beyond these, exp overflows to inf or underflows to 0.
EXP_OVERFLOW = 709.782712893384
EXP_UNDERFLOW = -745.1332191019412
#: 1/k! for k = 0 … 13: exp(r) on |r| ≤ ln2/2 to below half an ulp.
_EXP_TAYLOR = np.array([1.0 / math.factorial(k) for k in range(14)])
#: Integer exponents up to this are taken by repeated squaring.
_SQUARING_LIMIT = 64.0
#: hypot's scaling: operands above _HYPOT_LARGE or below _HYPOT_TINY are multiplied by
#: 2^∓600 (exactly) so that their squares neither overflow nor lose bits as subnormals, and
#: one below _HYPOT_EPS times the other adds less than half an ulp to it.
_HYPOT_SCALE = 2.0**-600
_HYPOT_LARGE = 2.0**511
_HYPOT_TINY = 2.0**-459
_HYPOT_EPS = 2.0**-54


@njit(cache=True, nogil=True)
def _exp1(x: float) -> float:
    """exp(x): x = k ln2 + r, exp(r) by its Taylor polynomial (Horner), times 2^k."""
    if x != x:
        return x
    if x > EXP_OVERFLOW:
        return math.inf
    if x < EXP_UNDERFLOW:
        return 0.0
    k = math.floor(x * INV_LN2 + 0.5)
    r = (x - k * LN2_HI) - k * LN2_LO
    p = _EXP_TAYLOR[13]
    for i in range(12, -1, -1):
        p = p * r + _EXP_TAYLOR[i]
    kk = int(k)
    if kk > 1023:  # 2^k itself would overflow before the product is rounded
        return math.ldexp(p * 2.0, kk - 1)
    return math.ldexp(p, kk)


@njit(cache=True, nogil=True)
def _log1(x: float) -> float:
    """log(x): x = m 2^e with m in [√½, √2), log m = 2 atanh s, s = (m − 1)/(m + 1),
    by its odd series to s²³."""
    if x != x or x < 0.0:
        return math.nan
    if x == 0.0:
        return -math.inf
    if x == math.inf:
        return x
    m, e = math.frexp(x)
    if m < 0.7071067811865476:
        m *= 2.0
        e -= 1
    s = (m - 1.0) / (m + 1.0)
    s2 = s * s
    series = 1.0 / 23.0
    for k in range(10, -1, -1):
        series = series * s2 + 1.0 / (2 * k + 1)
    return e * LN2_HI + (e * LN2_LO + 2.0 * s * series)


@step_kernel(inline="always")
def whole_power(x: float, n: int) -> float:
    """x^n for a whole n ≥ 0 by repeated squaring, the products in a fixed order."""
    result = 1.0
    while n:
        if n & 1:
            result *= x
        x *= x
        n >>= 1
    return result


@step_kernel(inline="always")
def _hypot_corrected(ax: float, ay: float) -> float:
    """√(ax² + ay²) for ax ≥ ay ≥ 0 of moderate size: the rounded square root h, less
    (h² − ax² − ay²) / 2h, the error of h's square computed without rounding error from
    h − ay or h − ax (Borges, "An improved algorithm for hypot(a, b)", 2019, without FMA)."""
    h = math.sqrt(ax * ax + ay * ay)
    if h <= 2.0 * ay:
        delta = h - ay
        t1 = ax * (2.0 * delta - ax)
        t2 = (delta - 2.0 * (ax - ay)) * delta
    else:
        delta = h - ax
        t1 = 2.0 * delta * (ax - 2.0 * ay)
        t2 = (4.0 * delta - ay) * ay + delta * delta
    return h - (t1 + t2) / (2.0 * h)


@step_kernel(inline="always")
def scalar_hypot(x: float, y: float) -> float:
    """√(x² + y²) without overflow or underflow on the way, within an ulp of the exact value,
    from additions, multiplications, divisions and one correctly rounded square root: the same
    bits on every machine (inf when either is infinite, else nan when either is nan)."""
    if math.isinf(x) or math.isinf(y):
        return math.inf
    if x != x or y != y:
        return x + y
    ax, ay = max(abs(x), abs(y)), min(abs(x), abs(y))
    if ax > _HYPOT_LARGE:
        if ay <= ax * _HYPOT_EPS:
            return ax + ay
        return _hypot_corrected(ax * _HYPOT_SCALE, ay * _HYPOT_SCALE) / _HYPOT_SCALE
    if ay < _HYPOT_TINY:
        if ax >= ay / _HYPOT_EPS:
            return ax + ay
        return _hypot_corrected(ax / _HYPOT_SCALE, ay / _HYPOT_SCALE) * _HYPOT_SCALE
    if ay <= ax * _HYPOT_EPS:
        return ax + ay
    return _hypot_corrected(ax, ay)


@njit(cache=True, nogil=True)
def scalar_power(x: float, y: float) -> float:
    """x^y for compiled callers (:func:`portable_power` is it over arrays), with the C
    library's conventions: 1 for y = 0 or x = 1; by repeated squaring for an integer
    |y| ≤ 64 (any sign of x; where that over- or underflows, as below); otherwise
    ±exp(y log |x|), negative for a negative x and an odd integer y, nan for a negative x and
    a fractional y; the limits at 0 and ±inf."""
    if y == 0.0 or x == 1.0:
        return 1.0
    if x != x or y != y:
        return math.nan
    if abs(y) == math.inf:
        ax = abs(x)
        if ax == 1.0:
            return 1.0
        return math.inf if (ax > 1.0) == (y > 0.0) else 0.0
    integer = y == math.floor(y)
    odd = integer and abs(y) < 2.0**53 and 0.5 * y != math.floor(0.5 * y)
    if integer and abs(y) <= _SQUARING_LIMIT:
        result = whole_power(x, int(abs(y)))
        if y > 0.0:
            return result
        if result != 0.0 and abs(result) != math.inf:
            return 1.0 / result
    negative = (x < 0.0 or (x == 0.0 and math.copysign(1.0, x) < 0.0)) and odd
    ax = abs(x)
    if ax == 0.0 or ax == math.inf:
        magnitude = math.inf if (ax == math.inf) == (y > 0.0) else 0.0
    elif x < 0.0 and not integer:
        return math.nan
    else:
        magnitude = _exp1(y * _log1(ax))
    return -magnitude if negative else magnitude


@njit(cache=True, nogil=True)
def _exp_all(x: np.ndarray, out: np.ndarray) -> None:
    for i in range(x.size):
        out[i] = _exp1(x[i])


@njit(cache=True, nogil=True)
def _log_all(x: np.ndarray, out: np.ndarray) -> None:
    for i in range(x.size):
        out[i] = _log1(x[i])


@njit(cache=True, nogil=True)
def _power_all(x: np.ndarray, y: np.ndarray, out: np.ndarray) -> None:
    for i in range(x.size):
        out[i] = scalar_power(x[i], y[i])


@njit(cache=True, nogil=True)
def _hypot_all(x: np.ndarray, y: np.ndarray, out: np.ndarray) -> None:
    for i in range(x.size):
        out[i] = scalar_hypot(x[i], y[i])


def _apply(kernel: Any, *args: Any) -> np.ndarray | float:
    """``kernel`` over ``args`` broadcast together as float64; a float for scalar input."""
    arrays = np.broadcast_arrays(*(np.asarray(a, dtype=np.float64) for a in args))
    out = np.empty(arrays[0].shape)
    kernel(*(np.ascontiguousarray(a).ravel() for a in arrays), out.reshape(-1))
    return float(out) if out.ndim == 0 else out


def portable_exp(x: Any) -> np.ndarray | float:
    """e^x, the same bits on every machine."""
    return _apply(_exp_all, x)


def portable_log(x: Any) -> np.ndarray | float:
    """The natural logarithm, the same bits on every machine."""
    return _apply(_log_all, x)


def portable_power(x: Any, y: Any) -> np.ndarray | float:
    """x^y (broadcast), the same bits on every machine."""
    return _apply(_power_all, x, y)


def portable_hypot(x: Any, y: Any) -> np.ndarray | float:
    """√(x² + y²) (broadcast; :func:`scalar_hypot`), the same bits on every machine."""
    return _apply(_hypot_all, x, y)


#: The ufuncs a PortableArray computes portably.
_PORTABLE = {np.exp: portable_exp, np.log: portable_log, np.power: portable_power,
             np.hypot: portable_hypot}
#: The ufuncs whose float results differ between machines and that have no portable form here.
_REFUSED = {np.exp2, np.expm1, np.log2, np.log10, np.log1p, np.logaddexp, np.logaddexp2,
            np.matmul, np.sin, np.cos, np.tan,
            np.arcsin, np.arccos, np.arctan, np.arctan2, np.sinh, np.cosh, np.tanh,
            np.arcsinh, np.arccosh, np.arctanh, np.cbrt, np.float_power}


#: numpy functions that hand a PortableArray to BLAS or to SIMD-unrolled sums of products.
_REFUSED_FUNCTIONS = {np.dot, np.vdot, np.inner, np.tensordot, np.einsum, np.linalg.norm}


def _portable_call(ufunc: np.ufunc, method: str, inputs: list[Any], kwargs: dict[str, Any]
                   ) -> Any:
    """A portable ufunc called plainly, or with ``out`` (written in place); its reductions,
    ``where`` or ``dtype`` are refused."""
    if method != "__call__" or set(kwargs) - {"out"}:
        raise TypeError(f"{ufunc.__name__}.{method} with {sorted(kwargs)} has no portable form")
    result = _PORTABLE[ufunc](*inputs)
    if "out" not in kwargs:
        return result
    target = kwargs["out"][0]
    target[...] = result
    return target


def _plain(value: Any) -> Any:
    return value.view(np.ndarray) if isinstance(value, PortableArray) else value


class PortableArray(np.ndarray):
    """An ndarray whose ``np.exp``, ``np.log`` and ``np.power`` (and ``**``) are the portable
    functions above (in float64); float results of other ufuncs and of numpy's functions
    (``np.where``, ``np.repeat`` …) stay PortableArrays, so a whole numpy computation started
    from one runs portably; the other transcendental ufuncs, matrix products (``@``,
    ``np.dot``, ``np.einsum`` …) and ``np.linalg.norm`` raise TypeError. Take
    ``np.asarray(result)`` to leave it."""

    def __array_function__(self, func: Any, types: Any, args: Any, kwargs: Any) -> Any:
        if func in _REFUSED_FUNCTIONS:
            raise TypeError(f"{func.__name__} has no portable form (uavplan.world.portable)")
        return _portable(super().__array_function__(func, types, args, kwargs))

    def __array_ufunc__(self, ufunc: np.ufunc, method: str, *inputs: Any, **kwargs: Any
                        ) -> Any:
        if ufunc in _REFUSED:
            raise TypeError(f"{ufunc.__name__} has no portable form (uavplan.world.portable)")
        plain = [_plain(value) for value in inputs]
        if "out" in kwargs:
            kwargs["out"] = tuple(_plain(value) for value in kwargs["out"])
        if ufunc in _PORTABLE:
            result = _portable_call(ufunc, method, plain, kwargs)
        else:
            result = getattr(ufunc, method)(*plain, **kwargs)
        return _portable(result)


def _portable(result: Any) -> Any:
    """A float array result as a PortableArray; anything else as it is."""
    if isinstance(result, np.ndarray) and result.dtype.kind == "f":
        return result.view(PortableArray)
    return result


def portable_normals(rng: np.random.Generator, count: int) -> np.ndarray:
    """``count`` standard normal variates by Marsaglia's polar method on ``rng``'s uniform
    doubles (which are exact from its integers) and :func:`portable_log`: numpy's own
    ``standard_normal`` takes the C library's ``log1p`` and ``exp`` in its tails, whose
    last bits may differ between machines."""
    normals: list[np.ndarray] = []
    have = 0
    while have < count:
        pairs = (count - have) * 2 // 3 + 8  # each pair is kept with chance π/4
        u, v = 2.0 * rng.random((2, pairs)) - 1.0
        s = u * u + v * v
        keep = (s > 0.0) & (s < 1.0)
        u, v, s = u[keep], v[keep], s[keep]
        factor = np.sqrt(-2.0 * np.asarray(portable_log(s)) / s)
        drawn = np.stack([u * factor, v * factor], axis=1).ravel()
        normals.append(drawn)
        have += drawn.size
    return np.concatenate(normals)[:count]
