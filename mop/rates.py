"""Rates of change and the integration rule of docs/mop.md (Rates).

A rate r(T) on 0 ≤ T ≤ 1 says how fast a change happens over its frame period.
What is applied on frame i of n is the total times the growth of the
normalised cumulative area C(t) = ∫₀ᵗ r / ∫₀¹ r over that frame:

    change_i = A · (C(i/n) − C((i−1)/n)),   i = 1..n

computed as differences of one array of cumulative values, so the n changes
add up to A (C(1) is exactly 1), with no drift from accumulating: added in
order in floating point they give A bit for bit in practice, and within
about n units in the last place of 2|A| whatever the rate (docs/mop.md,
benchmarks/total_drift.py).

A rate may dip below zero — anticipation: pull back, then go — as long as its
net area is positive and C stays between −OVERSHOOT and 1 + OVERSHOOT: the
change goes back before it starts, or past its end before it settles, by at
most OVERSHOOT times itself. The bound keeps the motion within one whole
change of its ends; for one dip, at the start or at the end, it also keeps
the net area at least a third of the rate's whole area, which dividing by it
would otherwise magnify without limit.

Built-in rates have closed-form areas; a TABLE is piecewise linear, integrated
exactly; a RATE formula is integrated by Gauss–Legendre quadrature on each
frame's interval."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from collections.abc import Callable

import numpy as np


# How far C may go below 0 or above 1, as a fraction of the whole change.
OVERSHOOT = 1.0


class RateError(ValueError):
    """A rate that cannot be used: no net area, or one whose dip below zero
    pulls the change back (or past its end) too far."""


_MEMO_NUMBERS = 1 << 22  # the fractions a rate keeps: 32 MB of them at most
_HELD = -1  # the memo's key for how many it keeps (a period length is never below 1)


@dataclass(frozen=True)
class Rate:
    """A rate by its cumulative area: `cumulative(t)` is C(t) for an array of t
    in [0, 1], with C(0) = 0 and C(1) = 1."""

    name: str
    cumulative: Callable[[np.ndarray], np.ndarray]
    # A built-in rate's r(T), and how a change at that rate looks: what the
    # hovers, completions and docs/mop.md say of it.
    formula: str = field(default="", compare=False)
    feel: str = field(default="", compare=False)
    # Periods of the same length share their fractions: a routine called many
    # times, a formula integrated once per length rather than per instance.
    _memo: dict = field(default_factory=dict, compare=False, repr=False)

    def fractions(self, n: int) -> np.ndarray:
        """C(i/n) for i = 0..n, with the ends exact (read-only)."""
        c = self._memo.get(n)
        if c is None:
            c = self.cumulative(np.arange(n + 1) / n)
            c[0], c[-1] = 0.0, 1.0
            c.setflags(write=False)
            # The built-in rates live as long as the process (a language
            # server's): the memo holds a bounded count of numbers, not one
            # array a period length, which a few KB of long periods made gigabytes.
            held = self._memo.get(_HELD, 0)
            if held + n + 1 <= _MEMO_NUMBERS:
                self._memo[n] = c
                self._memo[_HELD] = held + n + 1
        return c

    def changes(self, total: float, n: int) -> np.ndarray:
        """The change on each of n frames for a total change `total`."""
        c = total * self.fractions(n)
        return np.diff(c)

    def curve(self, samples: int) -> np.ndarray:
        """The rate itself, r(t)/max r, at `samples` evenly spaced times (for
        sparklines and hovers): the slope of C."""
        c = self.fractions(samples * 8)
        r = np.diff(c).reshape(samples, 8).sum(axis=1)
        top = r.max()
        return r / top if top > 0 else r


def _clip01(c: np.ndarray) -> np.ndarray:
    return np.clip(c, 0.0, 1.0)


LINEAR = Rate("LINEAR", lambda t: np.asarray(t, dtype=float).copy(), "1", "constant speed")
SINE = Rate("SINE", lambda t: _clip01((1.0 - np.cos(np.pi * np.asarray(t, dtype=float))) / 2.0),
            "sin(πT)", "slow in, fast, slow out (the paper's Figure 2)")
SLOWIN = Rate("SLOWIN", lambda t: np.asarray(t, dtype=float) ** 2, "T", "starts slowly, ends fast (accelerates)")
SLOWOUT = Rate("SLOWOUT", lambda t: (lambda t: t * (2.0 - t))(np.asarray(t, dtype=float)),
               "1 − T", "starts fast, slows to a stop")
BUILTIN: dict[str, Rate] = {r.name: r for r in (LINEAR, SINE, SLOWIN, SLOWOUT)}


# A rate's net area counts as none when it is below this fraction of the area
# of |r|: rounding can leave that much of a rate whose area is exactly zero.
_NO_AREA = 1e-9


def table_rate(name: str, values: list[float]) -> Rate:
    """An empirical rate: samples at equally spaced times over the period,
    linear between samples (a single value is a constant rate)."""
    v = np.asarray(values, dtype=float)
    if v.size == 0:
        raise RateError("a TABLE needs at least one value")
    if not np.all(np.isfinite(v)):
        raise RateError("TABLE values must be finite")
    if v.size == 1:
        if v[0] <= 0:
            raise RateError("a rate needs a positive area: " + ("every value is zero" if v[0] == 0 else
                                                                "its one value is negative"))
        return Rate(name, LINEAR.cumulative)
    # Only the shape of a rate matters: scaled to a largest size of 1, no
    # finite table (1e308, …) overflows in its areas.
    top = float(np.abs(v).max())
    if top > 0:
        v = v / top
    m = v.size - 1
    h = 1.0 / m
    # Area of each trapezoid, then the running total at each sample.
    seg = (v[:-1] + v[1:]) * h / 2.0
    total = float(seg.sum())
    if total <= _NO_AREA * float(np.abs(seg).sum()):
        raise RateError("a rate needs a positive area: " + ("every value is zero" if not v.any() else
                                                            "its part below zero outweighs the rest"))
    at = np.concatenate([[0.0], np.cumsum(seg)])
    signed = bool(np.any(v < 0))

    def cumulative(t: np.ndarray) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        k = np.minimum((t * m).astype(np.int64), m - 1)
        u = t - k * h  # time into segment k
        slope = (v[k + 1] - v[k]) / h
        area = at[k] + v[k] * u + slope * u * u / 2.0
        return area / total if signed else _clip01(area / total)

    if signed:
        # C is extreme where the rate crosses zero: at a sample, or inside a segment.
        k = np.flatnonzero(v[:-1] * v[1:] < 0)
        crossings = (k + v[k] / (v[k] - v[k + 1])) * h
        t = np.concatenate([np.arange(m + 1) * h, np.clip(crossings, 0.0, 1.0)])
        _within_overshoot(t, cumulative(t))
    return Rate(name, cumulative)


def _within_overshoot(t: np.ndarray, c: np.ndarray) -> None:
    """A signed rate's C (at times t) stays within the bound OVERSHOOT."""
    low, high = int(np.argmin(c)), int(np.argmax(c))
    if c[low] < -OVERSHOOT:
        raise RateError(f"its dip below zero is too deep: at T = {t[low]:.3g} the change has gone back by "
                        f"{-c[low]:.3g} times itself (at most {OVERSHOOT:g}; make the dip smaller or shorter)")
    if c[high] > 1.0 + OVERSHOOT:
        raise RateError(f"it overshoots too far: at T = {t[high]:.3g} the change has gone {c[high]:.3g} times "
                        f"its length (at most {1 + OVERSHOOT:g}; make the part below zero at the end smaller)")


# Gauss–Legendre nodes on [0, 1]: exact for polynomials of degree ≤ 15 on each
# frame's interval, and far below a frame's worth of error for smooth formulas.
_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
_GL_X = (_GL_X + 1.0) / 2.0
_GL_W = _GL_W / 2.0
_MIN_PIECES = 1024
# Where a formula rate is checked for being finite, and whether it dips below zero.
_CHECK_POINTS = np.linspace(0.0, 1.0, 1025)


def formula_rate(name: str, r: Callable[[np.ndarray], np.ndarray]) -> Rate:
    """A rate given by a formula in T, vectorised: `r(T)` takes an array."""
    def evaluate(t: np.ndarray) -> np.ndarray:
        with np.errstate(all="ignore"):
            y = np.broadcast_to(np.asarray(r(t), dtype=float), t.shape)
        return y

    probe = evaluate(_CHECK_POINTS)
    if not np.all(np.isfinite(probe)):
        k = int(np.argmax(~np.isfinite(probe)))
        raise RateError(f"the rate is not a finite number at T = {_CHECK_POINTS[k]:g}")
    # Rounding can make a rate that touches zero (T * (1 - T)) a hair negative: that is no dip.
    signed = bool(np.any(probe < -1e-12))

    def cumulative(t: np.ndarray) -> np.ndarray:
        # t rises from 0; each of its intervals is cut into enough pieces that
        # the whole period has at least _MIN_PIECES, for formulas that are
        # steep somewhere (T^0.5 at 0).
        t = np.asarray(t, dtype=float)
        pieces = max(1, -(-_MIN_PIECES // max(len(t) - 1, 1)))
        a, b = t[:-1], t[1:]
        cuts = a[:, None] + (b - a)[:, None] * (np.arange(pieces + 1) / pieces)[None, :]
        lo, hi = cuts[:, :-1].ravel(), cuts[:, 1:].ravel()
        nodes = lo[:, None] + (hi - lo)[:, None] * _GL_X[None, :]
        y = evaluate(nodes.ravel()).reshape(nodes.shape)
        if not signed:
            y = np.maximum(y, 0.0)
        seg = ((y @ _GL_W) * (hi - lo)).reshape(len(a), pieces).sum(axis=1)
        area = np.concatenate([[0.0], np.cumsum(seg)])
        if not np.all(np.isfinite(area)):
            raise RateError("the rate is not a finite number over the period")
        # A net area within rounding of zero (RATE T - 0.5) is zero on every
        # CPU: it must not come out a hair positive on one and be judged a
        # huge overshoot there, and "no area" on another.
        size = float(((np.abs(y) @ _GL_W) * (hi - lo)).sum())
        if area[-1] <= _NO_AREA * size:
            raise RateError("a rate needs a positive area" + (": its part below zero outweighs the rest"
                                                              if signed else ""))
        return area / area[-1] if signed else _clip01(area / area[-1])

    # The area over the whole period, checked once here rather than at every use.
    whole = cumulative(_CHECK_POINTS)
    if not math.isfinite(whole[-1]):
        raise RateError("the rate is not a finite number over the period")
    if signed:
        _within_overshoot(_CHECK_POINTS, whole)
    return Rate(name, cumulative)
