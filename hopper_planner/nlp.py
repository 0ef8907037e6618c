"""Bookkeeping for a CasADi NLP: named variable blocks and named constraint groups.

Names let the planner say *which* constraint is violated and at which knot, and let the plan
be unpacked without index arithmetic scattered through the code.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Optional, Sequence

import casadi as ca
import numpy as np


@dataclass
class VariableBlock:
    name: str
    start: int
    shape: tuple[int, int]  # (rows, cols): one row per knot / interval / contact


@dataclass
class Variables:
    """Decision variables x with their bounds."""

    symbols: list[Any] = field(default_factory=list)
    lower: list[np.ndarray] = field(default_factory=list)
    upper: list[np.ndarray] = field(default_factory=list)
    blocks: dict[str, VariableBlock] = field(default_factory=dict)
    size: int = 0

    def add(self, name: str, rows: int, cols: int, lower: Any, upper: Any) -> list[Any]:
        """A block of `rows` variables of dimension `cols`; returns one column per row."""
        sym = ca.SX.sym(name, cols, rows)
        self.symbols.append(ca.vec(sym))
        shape = (cols, rows)
        self.lower.append(np.broadcast_to(np.asarray(lower, float).reshape(-1, 1) if np.ndim(lower)
                                          else lower, shape).ravel(order="F").copy())
        self.upper.append(np.broadcast_to(np.asarray(upper, float).reshape(-1, 1) if np.ndim(upper)
                                          else upper, shape).ravel(order="F").copy())
        self.blocks[name] = VariableBlock(name, self.size, (rows, cols))
        self.size += rows * cols
        return [sym[:, i] for i in range(rows)]

    def pack(self, values: dict[str, np.ndarray]) -> np.ndarray:
        """{block name: array (rows, cols)} -> vector x; every block must be given."""
        out = np.zeros(self.size)
        for name, block in self.blocks.items():
            rows, cols = block.shape
            out[block.start:block.start + rows * cols] = np.asarray(
                values[name], float).reshape(block.shape).ravel()
        return out

    def set_bounds(self, name: str, row: int, lower: Sequence[float], upper: Sequence[float]) -> None:
        """Tighten the bounds of one row of a block (e.g. fix the final CoM)."""
        block = self.blocks[name]
        index = list(self.blocks).index(name)
        cols = block.shape[1]
        self.lower[index][row * cols:(row + 1) * cols] = lower
        self.upper[index][row * cols:(row + 1) * cols] = upper

    def vector(self) -> Any:
        return ca.vertcat(*self.symbols)

    def stripped(self) -> "Variables":
        """The same layout and bounds without symbols (picklable)."""
        return Variables([], [a.copy() for a in self.lower], [a.copy() for a in self.upper],
                         dict(self.blocks), self.size)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return np.concatenate(self.lower), np.concatenate(self.upper)

    def unpack(self, x: np.ndarray) -> dict[str, np.ndarray]:
        """Solution vector -> {block name: array (rows, cols)}."""
        x = np.asarray(x, float).ravel()
        return {b.name: x[b.start:b.start + b.shape[0] * b.shape[1]].reshape(b.shape)
                for b in self.blocks.values()}


@dataclass
class Constraints:
    """Constraint expressions g(x) with lower and upper bounds; every row has a group name
    and the knot (or interval) it belongs to."""

    exprs: list[Any] = field(default_factory=list)
    lower: list[float] = field(default_factory=list)
    upper: list[float] = field(default_factory=list)
    row_group: list[str] = field(default_factory=list)
    row_knot: list[Optional[int]] = field(default_factory=list)

    @property
    def size(self) -> int:
        return len(self.lower)

    def add(self, name: str, expr: Any, lower: Any, upper: Any, knot: Optional[int] = None) -> None:
        expr = ca.vec(expr if isinstance(expr, (ca.SX, ca.MX)) else ca.SX(expr))
        n = expr.shape[0]
        self.exprs.append(expr)
        self.lower.extend(np.broadcast_to(np.asarray(lower, float), (n,)).tolist())
        self.upper.extend(np.broadcast_to(np.asarray(upper, float), (n,)).tolist())
        self.row_group.extend([name] * n)
        self.row_knot.extend([knot] * n)

    def vector(self) -> Any:
        return ca.vertcat(*self.exprs) if self.exprs else ca.SX(0, 1)

    def groups(self) -> list[list[int]]:
        """Row indices of each group name, in the order the names first appear."""
        out: dict[str, list[int]] = {}
        for i, name in enumerate(self.row_group):
            out.setdefault(name, []).append(i)
        return list(out.values())

    def stripped(self) -> "Constraints":
        """The same rows, bounds and names without expressions (picklable)."""
        return Constraints([], list(self.lower), list(self.upper), list(self.row_group),
                           list(self.row_knot))

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return np.asarray(self.lower), np.asarray(self.upper)

    def violations(self, g: np.ndarray) -> np.ndarray:
        """Per-row violation of lower <= g <= upper, shape (size,)."""
        lower, upper = self.bounds()
        g = np.asarray(g, float).ravel()
        return np.maximum(np.maximum(lower - g, g - upper), 0.0)

    def worst(self, g: np.ndarray) -> tuple[float, str, Optional[int]]:
        """(largest violation, its group name, its knot)."""
        v = self.violations(g)
        if v.size == 0:
            return 0.0, "", None
        i = int(np.argmax(v))
        return float(v[i]), self.row_group[i], self.row_knot[i]

    def by_group(self, g: np.ndarray) -> dict[str, float]:
        """Largest violation in every group."""
        v = self.violations(g)
        out: dict[str, float] = {}
        for name, value in zip(self.row_group, v):
            out[name] = max(out.get(name, 0.0), float(value))
        return out
