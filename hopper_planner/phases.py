"""Phases and knots (Section II-B): which knot belongs to the contact, flight or landing set.

What one *step* is: one contact phase (stance). A schedule of n steps is the phase sequence
C F C ... C with n contact phases and n - 1 flight phases, starting and ending on the ground.

Knots: each phase spans ``knots_per_phase`` = K intervals — one K for every phase, or one per
phase (a flight that somersaults needs more); consecutive phases share their boundary knot, so
there are N = Σ K_j intervals (N = (2n - 1) K for a single K) and N + 1 knots, k = 0..N.
- landing set: the boundary knots between a flight and a contact phase (touchdown, lift-off).
  The foot is on the terrain there (eq. 2) and the force is zero.
- contact set: the other knots of contact phases, including knots 0 and N. Friction-cone gains γ
  (C) exist only here.
- flight set: the interior knots of flight phases. Foot positions p (D) and, per flight
  interval, limb velocities ṗ (E) exist here.
During a contact phase the foot stays at that phase's contact location (zero limb velocity,
enforced implicitly by using one variable).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Literal, Union

PhaseKind = Literal["contact", "flight"]


@dataclass(frozen=True)
class Phase:
    """One phase: its kind, its index among phases of that kind, and its knot span."""

    kind: PhaseKind
    index: int
    start: int
    end: int

    @property
    def knots(self) -> range:
        """All knots of the phase, boundary knots included."""
        return range(self.start, self.end + 1)

    @property
    def intervals(self) -> range:
        """Interval indices i (from knot i to knot i + 1) inside the phase."""
        return range(self.start, self.end)

    def knot_at(self, where: Literal["start", "middle", "end"]) -> int:
        """The phase's first, middle (rounded down) or last knot."""
        return {"start": self.start, "middle": (self.start + self.end) // 2, "end": self.end}[where]


@dataclass(frozen=True)
class PhaseSchedule:
    """The contact/flight timeline of a task: ``steps`` contact phases, K intervals per phase
    (an int for all phases, or a tuple with one K per phase, 2 steps - 1 of them)."""

    steps: int
    knots_per_phase: Union[int, tuple[int, ...]]

    def __post_init__(self) -> None:
        if self.steps < 1:
            raise ValueError("schedule.steps must be >= 1")
        if len(self.intervals_per_phase) != 2 * self.steps - 1:
            raise ValueError(f"schedule.knots_per_phase needs one value per phase "
                             f"({2 * self.steps - 1}), got {len(self.intervals_per_phase)}")
        if min(self.intervals_per_phase) < 2:
            raise ValueError("schedule.knots_per_phase must be >= 2")

    @property
    def intervals_per_phase(self) -> tuple[int, ...]:
        """K_j for every phase j, in order."""
        k = self.knots_per_phase
        return tuple(k) if isinstance(k, (tuple, list)) else (k,) * (2 * self.steps - 1)

    @cached_property
    def phases(self) -> tuple[Phase, ...]:
        out, start = [], 0
        for j, k in enumerate(self.intervals_per_phase):
            kind: PhaseKind = "contact" if j % 2 == 0 else "flight"
            out.append(Phase(kind, j // 2, start, start + k))
            start += k
        return tuple(out)

    @property
    def contact_phases(self) -> tuple[Phase, ...]:
        return tuple(p for p in self.phases if p.kind == "contact")

    @property
    def flight_phases(self) -> tuple[Phase, ...]:
        return tuple(p for p in self.phases if p.kind == "flight")

    @property
    def n_intervals(self) -> int:
        """N: the number of intervals; knots are 0..N."""
        return self.phases[-1].end

    @property
    def n_knots(self) -> int:
        return self.n_intervals + 1

    @cached_property
    def landing_set(self) -> tuple[int, ...]:
        return tuple(p.start for p in self.phases[1:])

    @cached_property
    def contact_set(self) -> tuple[int, ...]:
        landing = set(self.landing_set)
        return tuple(k for p in self.contact_phases for k in p.knots if k not in landing)

    @cached_property
    def flight_set(self) -> tuple[int, ...]:
        return tuple(k for p in self.flight_phases for k in range(p.start + 1, p.end))

    @cached_property
    def flight_intervals(self) -> tuple[int, ...]:
        """Intervals during which the foot moves by eq. (3)."""
        return tuple(i for p in self.flight_phases for i in p.intervals)

    @cached_property
    def stance_of_knot(self) -> tuple[int | None, ...]:
        """For each knot, the contact phase whose foot location it uses (None in flight)."""
        out: list[int | None] = [None] * self.n_knots
        for p in self.contact_phases:
            for k in p.knots:
                out[k] = p.index
        return tuple(out)

    def in_contact(self) -> list[bool]:
        """Per knot: True where the foot is on the ground (contact and landing sets)."""
        return [s is not None for s in self.stance_of_knot]
