"""What every constraint family of the NLP builds on: the task, its knots, and the bookkeeping.

A family (one module of this package) is a function ``build(nlp: NlpContext) -> None`` that
adds named constraint rows to ``nlp.constraints``; :mod:`.assembly` calls them in order.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Optional

import casadi as ca

from hopper_planner.formulation.parameters import Parameters
from hopper_planner.nlp import Constraints, Variables
from hopper_planner.phases import PhaseSchedule
from hopper_planner.task import Task


class Traced:
    """SX Functions of column arguments traced once and then inlined at every knot: calling
    them on SX arguments is much faster than re-tracing the Python expression each time."""

    def __init__(self) -> None:
        self._functions: dict[str, ca.Function] = {}

    def __call__(self, name: str, builder: Callable, sizes: tuple[int, ...]) -> ca.Function:
        if name not in self._functions:
            args = [ca.SX.sym(f"a{i}", n) for i, n in enumerate(sizes)]
            outputs = builder(*args)
            outputs = list(outputs) if isinstance(outputs, (tuple, list)) else [outputs]
            self._functions[name] = ca.Function(name, args, outputs)
        return self._functions[name]


@dataclass
class KnotVariables:
    """The decision variables of Section II-B laid out on the knots (lists of SX columns).

    (A) com[k] (3,) for k = 0..N (com[0] is the initial-state parameter), quat[k] (4,) the
        knot orientations ("lifted"), beta[i] (3,) and alpha[i] = cay(beta[i]) per interval;
    (B) dt[i] per interval;
    (C) gamma[j] (4,) per knot of the contact set (in ``phases.contact_set`` order);
    (D) stance[s] (3,) per contact phase and flight_foot[j] (3,) per flight-set knot; foot[k]
        is whichever of them knot k uses;
    (E) limb_velocity[j] (3,) per flight interval.
    """

    com: list
    quat: list
    beta: list
    alpha: list
    dt: list
    gamma: list
    stance: list
    flight_foot: list
    limb_velocity: list
    foot: list


@dataclass
class Impulses:
    """Discrete forces of every interval (eq. 11 or the linear split), lists of SX (3,):
    translational F⁻, F⁺ (world) and rotational F⁻ (body frame k), F⁺ (body frame k+1)."""

    force_left: list
    force_right: list
    torque_left: list
    torque_right: list


@dataclass
class NlpContext:
    """The NLP under construction."""

    task: Task
    phases: PhaseSchedule
    variables: Variables
    constraints: Constraints
    params: Parameters
    traced: Traced
    faces: Any = None                              # TerrainFaces: the terrain in the NLP
    knots: Optional[KnotVariables] = None
    force: list = field(default_factory=list)      # f_k (3,) per knot, eq. (4)
    impulses: Optional[Impulses] = None
    gaps: list = field(default_factory=list)       # GapAssignment per crossed gap
    objective: Any = 0.0

    def rows(self, columns: list) -> ca.SX:
        """Columns (d,) -> one SX matrix (d, M), for batched terrain calls."""
        return ca.horzcat(*columns)
