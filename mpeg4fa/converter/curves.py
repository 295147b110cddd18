"""The paper's transition functions, equations (1)-(4), and its start-state rules, equation (5).

Everything is exact so that the same input gives the same integers on every platform:

- time is normalised, tau = u / W with integers u, W (0 <= u < W);
- the start state of a transition (a_s, g_s) is kept in fixed point with :data:`STATE_BITS` fraction bits;
- linear and Hermite curves use integer arithmetic only;
- the exponential and logistic curves use :mod:`decimal` at 34 digits, whose ``exp`` is correctly rounded
  (so identical on every platform), never the float libm.

The printed (2) and (3) do not reach ``a`` at t = 1 and (3) has a sign typo; we use normalised forms with
f(0) = a_s and f(1) = a (spec_notes.md, "Transition functions").
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from decimal import ROUND_HALF_UP, Context, Decimal
from fractions import Fraction
from functools import lru_cache

__all__ = [
    "DEFAULT_LAMBDA",
    "ONE",
    "STATE_BITS",
    "Segment",
    "Transition",
    "brake_span",
    "evaluate",
    "overshoot_margin",
    "round_div",
    "start_state",
]

STATE_BITS = 32
ONE = 1 << STATE_BITS
"""Fixed-point 1.0 of a_s and g_s."""

_DEC = Context(prec=34, rounding=ROUND_HALF_UP)


class Transition(enum.Enum):
    """The transition function f(t) of a bookmark (the paper, section 4)."""

    LINEAR = "linear"  # (1)
    EXPONENTIAL = "exponential"  # (2), normalised
    LOGISTIC = "logistic"  # (3), sign fixed and normalised
    HERMITE = "hermite"  # (4), the default


DEFAULT_LAMBDA = {Transition.EXPONENTIAL: Fraction(1), Transition.LOGISTIC: Fraction(10)}
"""lambda of (2) (the paper's e^-t has rate 1) and of (3) (not given by the paper: 10, a visible S-curve)."""


@dataclass(frozen=True, slots=True)
class Segment:
    """One bookmark's transition on its track: from (a_s, g_s) at t0 to ``a`` at t0 + T, then ``a`` held.

    ``a_s`` and ``g_s`` are fixed point (x ONE); ``g_s`` is the slope per unit of normalised time of *this*
    segment (so a slope of s FAPU/ms is s * T here).
    """

    t0: int  # ms
    duration: int  # T, ms
    target: int  # a
    a_s: int = 0
    g_s: int = 0
    bookmark: int = -1  # index in the script, for reports
    brake: Fraction = Fraction(1)  # epsilon of the overshoot limit: the g_s term spans tau in [0, epsilon]


def round_div(num: int, den: int) -> int:
    """num / den rounded to the nearest integer, halves away from zero (den > 0)."""
    q = (2 * abs(num) + den) // (2 * den)
    return q if num >= 0 else -q


def _sigma(x: Decimal) -> Decimal:
    c = _DEC
    return c.divide(1, c.add(1, c.exp(c.minus(x))))


@lru_cache(maxsize=256)
def _shape_constants(transition: Transition, lam: Fraction) -> tuple[Decimal, Decimal, Decimal]:
    """(k, and the parts of s(tau) that do not depend on tau): computed once per (transition, lambda).

    Exponential: (k, 1 - e^(-k), 0); logistic: (k, sigma(-k/2), sigma(k/2)).  The same operations in the
    same context as inline, so the same digits.
    """
    c = _DEC
    k = c.divide(Decimal(lam.numerator), Decimal(lam.denominator))
    if transition is Transition.EXPONENTIAL:
        return k, c.subtract(1, c.exp(c.minus(k))), Decimal(0)
    half_k = c.divide(k, 2)
    return k, _sigma(c.minus(half_k)), _sigma(half_k)


def _shape(transition: Transition, lam: Fraction, u: int, w: int) -> Decimal:
    """s(tau) in [0, 1] with s(0) = 0, s(1) = 1 for the exponential and logistic forms.

    Every operation goes through the fixed 34-digit context, never the thread's default one.
    """
    c = _DEC
    tau = c.divide(Decimal(u), Decimal(w))
    k, first, second = _shape_constants(transition, lam)
    if transition is Transition.EXPONENTIAL:
        # (1 - e^(-k tau)) / (1 - e^(-k)): the paper's (2) scaled to reach a at t = 1.
        return c.divide(c.subtract(1, c.exp(c.minus(c.multiply(k, tau)))), first)
    # (3) with the sign fixed, 1 / (1 + e^(-lambda (t - 1/2))), rescaled from [sigma(0), sigma(1)] to [0, 1].
    low, high = first, second
    mid = _sigma(c.multiply(k, c.subtract(tau, Decimal("0.5"))))
    return c.divide(c.subtract(mid, low), c.subtract(high, low))


def _braked(seg: Segment, tau: Fraction) -> tuple[Fraction, Fraction]:
    """Value and slope (per unit tau), in fixed point, of the limited Hermite curve (brake epsilon < 1).

    f = a_s + (a - a_s)(3 tau^2 - 2 tau^3) + g_s eps b(tau / eps), b(s) = s (1 - s)^2 for s < 1, else 0:
    the paper's (4) with its g_s term compressed into [0, eps].  b(0) = 0, b'(0) = 1, b(1) = b'(1) = 0, so
    f(0) = a_s, f'(0) = g_s, f(1) = a, f'(1) = 0 and the curve is C1 at eps too.
    """
    d = seg.target * ONE - seg.a_s
    value = seg.a_s + d * (3 * tau**2 - 2 * tau**3)
    slope = d * (6 * tau - 6 * tau**2)
    eps = seg.brake
    if tau < eps:
        s = tau / eps
        value += seg.g_s * eps * s * (1 - s) ** 2
        slope += seg.g_s * (1 - s) * (1 - 3 * s)
    return value, slope


def overshoot_margin(a_s: int, target: int) -> Fraction:
    """The documented margin M of the overshoot limit, in FAPU (a_s fixed point, target an integer):
    an eighth of the largest of |a_s|, |a|, |a - a_s|, at least 1."""
    a_fixed = target * ONE
    return max(Fraction(max(abs(a_s), abs(a_fixed), abs(a_fixed - a_s)), 8 * ONE), Fraction(1))


def brake_span(a_s: int, g_s: int, target: int) -> Fraction:
    """epsilon of the overshoot limit (``overshoot="limit"``) for a Hermite segment from (a_s, g_s) to a.

    1 (the paper's curve (4) unchanged) when that curve stays within [min(a_s, a) - M, max(a_s, a) + M]
    (M: :func:`overshoot_margin`); else 27 M / (4 |g_s|) < 1, which keeps the limited curve within those
    bounds: its g_s term is at most |g_s| eps 4/27 = M (max of s (1 - s)^2 is 4/27) and the rest lies
    between a_s and a.  Exact rationals, no rounding.
    """
    if g_s == 0:
        return Fraction(1)
    a0, a1, g = Fraction(a_s, ONE), Fraction(target), Fraction(g_s, ONE)
    d = a1 - a0
    margin = overshoot_margin(a_s, target)
    # f'(t) = (1 - t)(6 d t + g (1 - 3 t)): the only turning point inside (0, 1) is t* = g / (3 g - 6 d).
    lo, hi = min(a0, a1), max(a0, a1)
    if 3 * g != 6 * d:
        t = g / (3 * g - 6 * d)
        if 0 < t < 1:
            peak = a0 + d * (3 * t**2 - 2 * t**3) + g * (t**3 - 2 * t**2 + t)
            if not lo - margin <= peak <= hi + margin:
                return 27 * margin / (4 * abs(g))
    return Fraction(1)


def _value_fixed(seg: Segment, transition: Transition, lam: Fraction, u: int, w: int) -> tuple[int, int]:
    """f(tau) as an exact fraction (numerator, denominator); for (2) and (3) rounded to 1/ONE first."""
    a_fixed = seg.target * ONE
    if transition is Transition.HERMITE and seg.brake != 1:
        value = _braked(seg, Fraction(u, w))[0]
        return value.numerator, value.denominator * ONE
    if transition is Transition.HERMITE:
        # (4): f = a_s + (a - a_s)(3 tau^2 - 2 tau^3) + g_s (tau^3 - 2 tau^2 + tau), times W^3.
        num = (
            seg.a_s * w**3
            + (a_fixed - seg.a_s) * (3 * u * u * w - 2 * u**3)
            + seg.g_s * (u**3 - 2 * u * u * w + u * w * w)
        )
        return num, ONE * w**3
    if transition is Transition.LINEAR:
        return seg.a_s * w + (a_fixed - seg.a_s) * u, ONE * w  # (1)
    s = _shape(transition, lam, u, w)
    step = _DEC.multiply(Decimal(a_fixed - seg.a_s), s)  # in 1/ONE units
    return int(_DEC.add(Decimal(seg.a_s), step).to_integral_value(rounding=ROUND_HALF_UP)), ONE


def evaluate(seg: Segment, transition: Transition, lam: Fraction, u: int, w: int) -> int:
    """The FAP value at tau = u / w inside the transition (0 <= u < w), rounded half away from zero."""
    num, den = _value_fixed(seg, transition, lam, u, w)
    return round_div(num, den)


def start_state(prev: Segment, transition: Transition, lam: Fraction, t0: int, duration: int) -> tuple[int, int]:
    """(a_s, g_s) in fixed point for a bookmark at ``t0`` with transition time ``duration`` (section 4).

    - The previous transition has finished (t0 - prev.t0 >= prev.T): a_s = previous a, g_s = 0.
    - It is interrupted at tau: a_s = f(tau), the amplitude actually reached; for Hermite g_s is the slope
      there by equation (5), rescaled from the previous segment's normalised time to this one's
      (g_new = g_old * T_new / T_old), so that the curve is C1 in milliseconds.
    """
    elapsed = t0 - prev.t0
    if elapsed >= prev.duration:
        return prev.target * ONE, 0
    u, w = elapsed, prev.duration
    num, den = _value_fixed(prev, transition, lam, u, w)
    a_s = round_div(num * ONE, den)
    if transition is not Transition.HERMITE:
        return a_s, 0
    if prev.brake != 1:  # the limited curve's slope at tau, rescaled as (5)'s below
        slope = _braked(prev, Fraction(u, w))[1]
        return a_s, round_div(slope.numerator * duration, slope.denominator * prev.duration)
    # (5): g(tau) = (6 tau^2 - 6 tau)(a_s - a) + (3 tau^2 - 4 tau + 1) g_s, times W^2.
    g_num = (6 * u * u - 6 * u * w) * (prev.a_s - prev.target * ONE) + (3 * u * u - 4 * u * w + w * w) * prev.g_s
    g_s = round_div(g_num * duration, w * w * prev.duration)
    return a_s, g_s
