"""Piecewise-linear 1-D profiles (the cross-section of a ridge, gap or block) and their smoothing."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from hopper_planner.terrain import smooth

Mode = Literal["central", "upper"]


@dataclass(frozen=True)
class Profile:
    """v(s): linear between breakpoints (s_i, v_i), constant outside them.

    Written as v_0 + Σ_i Δa_i max(0, s - s_i), with Δa_i the slope change at breakpoint i.
    """

    s: np.ndarray  # (n,) strictly increasing
    v: np.ndarray  # (n,)

    def __post_init__(self) -> None:
        if self.s.ndim != 1 or self.s.shape != self.v.shape or np.any(np.diff(self.s) <= 0):
            raise ValueError("profile breakpoints must be a strictly increasing 1-D array")

    @property
    def slope_changes(self) -> np.ndarray:
        """Δa_i at each breakpoint, shape (n,)."""
        slopes = np.concatenate([[0.0], np.diff(self.v) / np.diff(self.s), [0.0]])
        return np.diff(slopes)

    def sharp(self, s: np.ndarray) -> np.ndarray:
        """Exact profile value at s (any shape)."""
        return np.interp(s, self.s, self.v)

    def smooth(self, s: Any, height_tolerance: float, mode: Mode) -> Any:
        """Smooth profile. ``upper`` never lies below :meth:`sharp`; ``central`` is closest.

        Each kink is smoothed over a width height_tolerance / |Δa|, so that the height error
        at any kink is at most height_tolerance ln 2.
        """
        total: Any = float(self.v[0])
        for s_i, da in zip(self.s, self.slope_changes):
            if da == 0.0:
                continue
            width = height_tolerance / abs(da)
            if mode == "upper" and da < 0.0:
                total = total + da * smooth.hinge_lower(s - s_i, width)
            else:
                total = total + da * smooth.hinge_upper(s - s_i, width)
        return total
