"""The unified NLP of Section II-B, one module per constraint family (see :mod:`.assembly`)."""
from hopper_planner.formulation.assembly import FAMILIES, Formulation
from hopper_planner.formulation.gaps import GapAssignment, assign_gaps

__all__ = ["FAMILIES", "Formulation", "GapAssignment", "assign_gaps"]
