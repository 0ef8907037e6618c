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

from dataclasses import dataclass
from typing import Callable

import casadi as ca
import numpy as np

from hopper_planner.formulation import (clearance, contact, dynamics, friction_cone, gaps, knots,
                                        limb, objective, orientation, terminal)
from hopper_planner.formulation.context import NlpContext, Traced
from hopper_planner.formulation.derivatives import (Maker, NlpFunctions, derivative_pieces,
                                                    deserialise, serialise)
from hopper_planner.formulation.parameters import Parameters
from hopper_planner.formulation.terrain_faces import FaceBatch, TerrainFaces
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


@dataclass
class Snapshot:
    """A built formulation as plain data (what the disk cache keeps): the variable and
    constraint layout with their bounds, the parameters' names and sizes, the gaps' flights,
    the deferred face batches, and the serialised derivative pieces."""

    variables: Variables
    constraints: Constraints
    parameters: Parameters
    gap_assignments: list
    batches: list[FaceBatch]
    pieces: dict[str, Maker]  # text, or a native library's loaders


class Formulation:
    """The NLP of one task structure: ``variables``, ``constraints``, the parameters, the NLP's
    functions (``functions``, :mod:`.derivatives`) and, when built here rather than restored
    from a :class:`Snapshot`, the knot quantities in ``nlp`` (an :class:`NlpContext`)."""

    def __init__(self, task: Task):
        self.task = task
        self.phases = task.phases
        self.variables = Variables()
        self.constraints = Constraints()
        self.parameters = Parameters()
        self.nlp: NlpContext | None = NlpContext(
            task=task, phases=self.phases, variables=self.variables,
            constraints=self.constraints, params=self.parameters, traced=Traced(),
            faces=TerrainFaces(task.terrain))
        self.nlp.knots = knots.declare(self.nlp)
        for _, build in FAMILIES:
            build(self.nlp)
        self.objective = self.nlp.objective
        self.gap_assignments = self.nlp.gaps
        k_, imp = self.nlp.knots, self.nlp.impulses
        # what a plan is read from: com (3, N+1), quat (4, N+1), foot (3, N+1), force
        # (3, N+1), dt (1, N), force impulses F⁻, F⁺ (3, N), torque impulses F⁻, F⁺ (3, N),
        # α (4, N)
        outputs = [ca.horzcat(*k_.com), ca.horzcat(*k_.quat), ca.horzcat(*k_.foot),
                   ca.horzcat(*self.nlp.force), ca.vertcat(*k_.dt).T,
                   ca.horzcat(*imp.force_left), ca.horzcat(*imp.force_right),
                   ca.horzcat(*imp.torque_left), ca.horzcat(*imp.torque_right),
                   ca.horzcat(*k_.alpha)]
        faces = self.nlp.faces
        self._pieces = derivative_pieces(self.variables.vector(), self.parameter_vector(),
                                         self.objective, self.constraints.vector(), outputs,
                                         faces, self.constraints.groups())
        self._batches = [call.spec() for call in faces.deferred]
        self.functions = NlpFunctions(self._pieces, self._batches, task.terrain)

    # -- the disk cache ----------------------------------------------------------------------
    def snapshot(self, with_pieces: bool = True) -> Snapshot:
        """This formulation as plain data (symbols dropped, derivative pieces serialised; none
        with `with_pieces` False: the layout a native library's entry keeps beside it)."""
        return Snapshot(variables=self.variables.stripped(),
                        constraints=self.constraints.stripped(),
                        parameters=self.parameters.stripped(),
                        gap_assignments=list(self.gap_assignments), batches=self._batches,
                        pieces=serialise(self._pieces) if with_pieces else {})

    def pieces(self) -> dict[str, ca.Function]:
        """Every derivative piece as a Function (the Hessian differentiated if it was not)."""
        return {name: self._pieces[name] for name in self._pieces.names()}

    @classmethod
    def restore(cls, task: Task, snapshot: Snapshot) -> "Formulation":
        """The formulation `snapshot` was taken of, for `task` (of the same structure), without
        building or differentiating anything; ``nlp`` is None."""
        form = cls.__new__(cls)
        form.task, form.phases = task, task.phases
        form.variables, form.constraints = snapshot.variables, snapshot.constraints
        form.parameters, form.gap_assignments = snapshot.parameters, snapshot.gap_assignments
        form.nlp, form.objective = None, None
        form._batches, form._pieces = snapshot.batches, deserialise(snapshot.pieces)
        form.functions = NlpFunctions(form._pieces, form._batches, task.terrain)
        return form

    # -- parameters and bounds: what may change between solves of one structure ---------------
    def parameter_vector(self) -> ca.SX:
        return self.parameters.vector()

    def parameter_values(self, task: Task) -> np.ndarray:
        """Numeric parameters of `task` (same structure as the one this was built for)."""
        return self.parameters.values(task)

    def bounds(self, task: Task) -> tuple[np.ndarray, np.ndarray]:
        """Variable bounds for `task`: the structural ones plus its goal."""
        return terminal.goal_bounds(self.variables, task)

    def constraint_function(self) -> ca.Function:
        """(x, p) -> g, the constraint rows (for residual checks)."""
        return self.functions.constraints()

    # -- outputs -----------------------------------------------------------------------------
    def output_function(self) -> ca.Function:
        """(x, p) -> (com (3, N+1), quat (4, N+1), foot (3, N+1), force (3, N+1), dt (1, N),
        force impulses F⁻, F⁺ (3, N), torque impulses F⁻, F⁺ (3, N), α (4, N))."""
        return self.functions.outputs()
