"""Piecewise-linear 1-D shapes (a feature's cross-section, or its extent along an axis) and
their smooth stand-ins, with breakpoints that may be CasADi symbols (a dilation that depends on
the motion) while slopes stay numbers.

A shape is a sum of hinges v(s) = Σ_i Δa_i max(0, s - s_i); each hinge is smoothed over a width
``height_tolerance / (scale |Δa_i|)`` so that, scaled by the feature's height ``scale``, the
height error at a kink is at most ``height_tolerance ln 2``. Modes:
- ``central``: closest to the sharp shape (the contact surface);
- ``upper``: never below the sharp shape (convex kinks by softplus, concave by its lower
  stand-in) — envelopes of features that rise;
- ``lower``: never above it — envelopes of features that sink (their depth may only shrink).
"""
from __future__ import annotations

from typing import Any, Literal, Sequence

import numpy as np

from hopper_planner.terrain import smooth

Mode = Literal["central", "upper", "lower"]


def _hinge(x: Any, slope_change: float, width: float, mode: Mode) -> Any:
    """slope_change * max(0, x), smoothed on the side `mode` asks for."""
    rises = slope_change > 0.0
    if mode == "central" or (mode == "upper") == rises:
        return slope_change * smooth.hinge_upper(x, width)
    return slope_change * smooth.hinge_lower(x, width)


def hinges(s: Any, points: Sequence[Any], slope_changes: Sequence[float], scale: float,
           tolerance: float, mode: Mode) -> Any:
    """Σ Δa_i max(0, s - s_i), smoothed per `mode` (sharp when tolerance is 0)."""
    total: Any = 0.0
    for point, da in zip(points, slope_changes):
        if da == 0.0:
            continue
        if tolerance <= 0.0:
            total = total + da * np.maximum(0.0, s - point)
        else:
            total = total + _hinge(s - point, da, tolerance / (abs(scale) * abs(da)), mode)
    return total


def trapezoid(s: Any, low: Any, high: Any, run_in: float, run_out: float, scale: float,
              tolerance: float, mode: Mode) -> Any:
    """0 before low - run_in, rising to 1 at low, 1 until high, back to 0 at high + run_out.
    `low` and `high` may be symbols; the shape stays a sum of four hinges when the ramps
    overlap (high < low), which then lies below the true overlap (a lower bound)."""
    return hinges(s, [low - run_in, low, high, high + run_out],
                  [1.0 / run_in, -1.0 / run_in, -1.0 / run_out, 1.0 / run_out],
                  scale, tolerance, mode)


def ramp(s: Any, start: Any, run: float, scale: float, tolerance: float, mode: Mode) -> Any:
    """0 before start, rising linearly to 1 at start + run, 1 beyond."""
    return hinges(s, [start, start + run], [1.0 / run, -1.0 / run], scale, tolerance, mode)


def clamp_low(v: Any, scale: float, tolerance: float, mode: Mode) -> Any:
    """max(0, v), smoothed per `mode` (v is a shape value in [.., 1])."""
    return hinges(v, [0.0], [1.0], scale, tolerance, mode)


def sharp_trapezoid(s: np.ndarray, low: float, high: float) -> np.ndarray:
    """The indicator of [low, high] (vertical walls), any shape of s."""
    return ((s >= low) & (s <= high)).astype(float)


def grown_interval(s: Any, low: float, high: float, d: Any, run: float, scale: float,
                   tolerance: float) -> Any:
    """>= the maximum over ±d of the indicator of [low, high]: walls outside, smoothed up."""
    return trapezoid(s, low - d, high + d, run, run, scale, tolerance, "upper")


def shrunk_interval(s: Any, low: float, high: float, d: Any, run: float, scale: float,
                    tolerance: float) -> Any:
    """<= the minimum over ±d of the indicator of [low, high]: walls inside, smoothed down,
    kept >= 0 (an interval narrower than 2d is gone)."""
    shape = trapezoid(s, low + d + run, high - d - run, run, run, scale, tolerance, "lower")
    return clamp_low(shape, scale, tolerance, "lower")


def central_interval(s: Any, low: float, high: float, run: float, inside: bool, scale: float,
                     tolerance: float) -> Any:
    """The indicator of [low, high] with sloped walls, outside it (a raised box) or inside it
    (a hole; the walls then meet in the middle of an interval narrower than 2 run)."""
    if inside:
        run = min(run, (high - low) / 2.0)
        return trapezoid(s, low + run, high - run, run, run, scale, tolerance, "central")
    return trapezoid(s, low, high, run, run, scale, tolerance, "central")
