"""Gaps (Case 2): "unless we model the gap in the formulation, it is very difficult to
converge ... we select the desired flight phase where the jump takes place". Each gap band the
walk crosses is assigned to one flight; every foothold before that flight keeps
``gap_edge_margin`` before the gap, every foothold after it as far beyond.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from hopper_planner.formulation.context import NlpContext
from hopper_planner.task import Task
from hopper_planner.terrain import GapBand


@dataclass(frozen=True)
class GapAssignment:
    """A gap band crossed during flight ``flight_phase``; the travel direction decides sides."""

    band: GapBand
    flight_phase: int
    forward: bool  # True when the robot travels towards increasing band coordinate

    def before(self, contact_index: int) -> bool:
        """True when foothold `contact_index` must lie on the start side of the gap... in the
        band's own coordinate: below ``band.start`` (forward travel) or above ``band.end``."""
        return (contact_index <= self.flight_phase) == self.forward


def assign_gaps(task: Task) -> list[GapAssignment]:
    """Gaps to the flights that cross them: explicit from the task, else from the straight line.

    Automatic choice: contact locations spaced evenly from start to goal (the initial guess);
    each gap goes to the flight whose straight path crosses the gap's middle.
    """
    c0 = np.asarray(task.initial.com[:2])
    cf = np.asarray(task.goal.com[:2])
    bands = task.terrain.gaps_along(c0, cf)
    if not bands:
        return []
    n = task.schedule.steps
    out = []
    explicit = {g.gap: g.flight_phase for g in (task.constraints.gap_crossings or [])}
    for index, band in enumerate(bands):
        s0, sf = band.coordinate(c0), band.coordinate(cf)
        forward = bool(sf >= s0)
        if index in explicit:
            out.append(GapAssignment(band, explicit[index], forward))
            continue
        lo, hi = min(s0, sf), max(s0, sf)
        middle = (band.start + band.end) / 2.0
        if not (lo < middle < hi) or n < 2:
            continue  # the straight path does not cross this gap
        stations = np.linspace(s0, sf, n)
        crossing = int(np.searchsorted(np.sort(stations), middle) - 1)
        crossing = min(max(crossing, 0), n - 2)
        out.append(GapAssignment(band, crossing if forward else n - 2 - crossing, forward))
    return out


def band_values(task: Task) -> list[float]:
    """direction (2), start and end of each gap band the task's flights cross, in the order of
    :func:`assign_gaps`: the parameter ``gap_bands``. The bands come from the terrain sampled
    along the start-goal line, so their numbers move with the start by up to the sampling step
    (and a replan's start always moves): as parameters they leave the compiled NLP to every
    start, where as constants each replan was a new structure and a new build."""
    return [float(v) for g in assign_gaps(task)
            for v in (*g.band.direction, g.band.start, g.band.end)]


def build(nlp: NlpContext) -> None:
    nlp.gaps = assign_gaps(nlp.task)
    if not nlp.gaps:
        return
    margin = nlp.task.formulation.clearance.gap_edge_margin
    contacts = nlp.phases.contact_phases
    bands = nlp.params.add("gap_bands", 4 * len(nlp.gaps))
    for j, g in enumerate(nlp.gaps):
        u, start, end = bands[4 * j:4 * j + 2], bands[4 * j + 2], bands[4 * j + 3]
        for i, r in enumerate(nlp.knots.stance):
            s = ca.dot(u, r[:2])
            if g.before(i):  # s <= start - margin
                nlp.constraints.add("gap_footholds", s - (start - margin), -ca.inf, 0.0,
                                    contacts[i].start)
            else:            # s >= end + margin
                nlp.constraints.add("gap_footholds", s - (end + margin), 0.0, ca.inf,
                                    contacts[i].start)
