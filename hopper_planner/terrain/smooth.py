"""Smooth stand-ins for the hinge max(0, x), with one-sided guarantees.

A piecewise-linear terrain profile is a sum of hinges; replacing each by a smooth function that
is never below it (convex kinks) or never above it (concave kinks) yields a smooth profile that
is never below the sharp one: the clearance envelope. Widths are in the hinge's argument units;
the height error near a kink of slope change Δa with width ε is at most |Δa| ε ln 2 and decays
exponentially away from it. Works on numpy arrays and CasADi symbols.
"""
from __future__ import annotations

import math
from typing import Any

import casadi as ca
import numpy as np

from hopper_planner.backend import is_symbolic


def _ops(x: Any):
    return (ca.fmax, ca.fabs, ca.exp, ca.log1p) if is_symbolic(x) else (
        np.maximum, np.abs, np.exp, np.log1p)


def softplus(x: Any, width: float) -> Any:
    """ε log(1 + e^{x/ε}) ≥ max(0, x), written to neither overflow nor lose smoothness."""
    fmax, fabs, exp, log1p = _ops(x)
    return fmax(x, 0.0) + width * log1p(exp(-fabs(x) / width))


def sech_half(x: Any, width: float) -> Any:
    """sech(x / 2ε) in an overflow-free form."""
    _, fabs, exp, _ = _ops(x)
    e = exp(-fabs(x) / (2.0 * width))
    return 2.0 * e / (1.0 + e * e)


def hinge_upper(x: Any, width: float) -> Any:
    """Smooth function ≥ max(0, x), equal to it far from 0."""
    return softplus(x, width)


def hinge_lower(x: Any, width: float) -> Any:
    """Smooth function ≤ max(0, x), equal to it far from 0.

    Uses ln(1 + e^{-|y|}) ≤ ln 2 sech(y / 2), so softplus minus ε ln 2 sech never exceeds the
    hinge (checked in test_terrain).
    """
    return softplus(x, width) - width * math.log(2.0) * sech_half(x, width)
