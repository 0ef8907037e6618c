"""The unified NLP of Section II-B, assembled from its constraint families.

Each family lives in its own module and is listed in :data:`FAMILIES`, in build order:
- ``friction_cone``: (f) eq. (4), the force at every knot from the gains γ (C);
- ``dynamics``: (a), (b) eqs. (12)-(16) and the per-interval turn bound;
- ``contact``: (d) eq. (2) at landing knots, landing flatness;
- ``limb``: (e) eq. (3), (h) eq. (6);
- ``clearance``: (g) eq. (5) and the between-knot clearance of foot and body;
- ``orientation``: orientation targets inside flights (Case 3);
- ``terminal``: (c) the final state;
- ``gaps``: the flight assigned to each gap and the footholds on either side (Case 2);
- ``objective``: o(x), zero by default.
Variables (A)-(E) and bounds (i), (j) are declared by :mod:`.knots`.
"""
from __future__ import annotations

from typing import Callable

import casadi as ca
import numpy as np

from hopper_planner.formulation import (clearance, contact, dynamics, friction_cone, gaps, knots,
                                        limb, objective, orientation, terminal)
from hopper_planner.formulation.context import NlpContext, Parameters, Traced
from hopper_planner.formulation.terrain_faces import NlpFunctions, TerrainFaces
from hopper_planner.nlp import Constraints, Variables
from hopper_planner.task import Task

FAMILIES: tuple[tuple[str, Callable[[NlpContext], None]], ...] = (
    ("friction_cone", friction_cone.build),
    ("dynamics", dynamics.build),
    ("contact", contact.build),
    ("limb", limb.build),
    ("clearance", clearance.build),
    ("orientation", orientation.build),
    ("terminal", terminal.build),
    ("gaps", gaps.build),
    ("objective", objective.build),
)


class Formulation:
    """The NLP of one task structure: ``variables``, ``constraints``, ``objective``, the
    parameters, and the knot quantities in ``nlp`` (an :class:`NlpContext`)."""

    def __init__(self, task: Task):
        self.task = task
        self.phases = task.phases
        self.variables = Variables()
        self.constraints = Constraints()
        self.nlp = NlpContext(task=task, phases=self.phases, variables=self.variables,
                              constraints=self.constraints, params=Parameters(), traced=Traced(),
                              faces=TerrainFaces(task.terrain))
        self.nlp.knots = knots.declare(self.nlp)
        for _, build in FAMILIES:
            build(self.nlp)
        self.objective = self.nlp.objective
        self.gap_assignments = self.nlp.gaps
        self.functions = NlpFunctions(self.variables.vector(), self.parameter_vector(),
                                      self.objective, self.constraints.vector(), self.nlp.faces)
        self._outputs: ca.Function | None = None

    # -- parameters and bounds: what may change between solves of one structure ---------------
    def parameter_vector(self) -> ca.SX:
        return self.nlp.params.vector()

    def parameter_values(self, task: Task) -> np.ndarray:
        """Numeric parameters of `task` (same structure as the one this was built for)."""
        return self.nlp.params.values(task)

    def bounds(self, task: Task) -> tuple[np.ndarray, np.ndarray]:
        """Variable bounds for `task`: the structural ones plus its goal."""
        return terminal.goal_bounds(self.variables, task)

    def constraint_function(self) -> ca.Function:
        """(x, p) -> g, the constraint rows (for residual checks)."""
        return self.functions.function("constraints", [self.constraints.vector()])

    # -- outputs -----------------------------------------------------------------------------
    def output_function(self) -> ca.Function:
        """(x, p) -> (com (3, N+1), quat (4, N+1), foot (3, N+1), force (3, N+1), dt (1, N),
        force impulses F⁻, F⁺ (3, N), torque impulses F⁻, F⁺ (3, N), α (4, N)); built once."""
        if self._outputs is None:
            k_, imp = self.nlp.knots, self.nlp.impulses
            self._outputs = self.functions.function("outputs", [
                ca.horzcat(*k_.com), ca.horzcat(*k_.quat), ca.horzcat(*k_.foot),
                ca.horzcat(*self.nlp.force), ca.vertcat(*k_.dt).T,
                ca.horzcat(*imp.force_left), ca.horzcat(*imp.force_right),
                ca.horzcat(*imp.torque_left), ca.horzcat(*imp.torque_right),
                ca.horzcat(*k_.alpha)])
        return self._outputs
