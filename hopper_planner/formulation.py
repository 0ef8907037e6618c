"""The unified NLP of Section II-B: variables (A)-(E), constraints (a)-(j), task extras.

Variables, with the knot sets of :mod:`hopper_planner.phases`:
  (A) CoM positions c_k (k = 1..N; c_0 is given) and orientation increments β_k per interval;
      the knot orientations q_k are kept as variables tied by q_{k+1} = q_k ⊗ cay(β_k)
      ("lifted", NOTES: sparse and 5-10x faster than chaining the products);
  (B) interval durations dt_k in [dt_min, dt_max] (i);
  (C) friction-cone gains γ ∈ [0, γ_max]^4 at contact knots (j);
  (D) foot positions at flight knots, and one contact location per contact phase (the foot at
      that phase's landing knots and, being fixed in contact, at all its knots);
  (E) limb velocities per flight interval.
Constraints:
  (a) translational DEL eqs. (12)-(13) and rotational eqs. (14)-(16) (14 corrected, see
      integrators), scaled by 1/m and 1/I_max;
  (b) initial velocity and body angular velocity inside (13) and (16); c_0, q_0 are constants;
  (c) final CoM as bounds on c_N; optional final orientation on three quaternion components;
  (d) contact locations on the terrain surface, eq. (2);
  (e) forward-Euler foot kinematics in flight, eq. (3);
  (f) forces in vertex form, eq. (4), f = m g Σ γ_i (n + μ t_i) with the terrain frame at the
      contact location; zero at flight and landing knots;
  (g) foot above the terrain in flight, eq. (5), and between knots (below);
  (h) kinematic box in the body frame, eq. (6), at every knot;
  (i), (j) bounds.
Between-knot clearance (the paper's warning in Case 1): along every interval the foot and the
CoM move linearly between knots; at ``samples_per_interval`` evenly spaced points of each
interval the foot must clear the terrain envelope dilated by ρ_f, and the CoM must clear the
envelope dilated by body radius + ρ_b by the body radius (a sphere enclosing the cuboid), while
each interval's horizontal travel is at most samples_per_interval x ρ. Then no point between
samples can be closer than the margin to the sharp terrain (see docs/formulation.md).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import casadi as ca
import numpy as np

from hopper_planner import integrators as I
from hopper_planner import quaternion as Q
from hopper_planner.nlp import Constraints, Variables
from hopper_planner.phases import PhaseSchedule
from hopper_planner.task import Task
from hopper_planner.terrain import GapBand

_N_RAYS = 4  # vertex form of the linearised friction cone: ±t1, ±t2


@dataclass
class GapAssignment:
    """A gap band crossed during flight ``flight_phase``; the travel direction decides sides."""

    band: GapBand
    flight_phase: int
    forward: bool  # True when the robot travels towards increasing band coordinate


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
        forward = sf >= s0
        if index in explicit:
            out.append(GapAssignment(band, explicit[index], forward))
            continue
        lo, hi = min(s0, sf), max(s0, sf)
        if not (lo < (band.start + band.end) / 2.0 < hi) or n < 2:
            continue  # the straight path does not cross this gap
        stations = np.linspace(s0, sf, n)
        middle = (band.start + band.end) / 2.0
        crossing = int(np.searchsorted(np.sort(stations), middle) - 1)
        crossing = min(max(crossing, 0), n - 2)
        out.append(GapAssignment(band, crossing if forward else n - 2 - crossing, forward))
    return out


class Formulation:
    """Builds the NLP of a task. After construction: ``variables``, ``constraints``,
    ``objective``, and the symbolic knot quantities ``com``, ``quat``, ``foot``, ``force``,
    ``dt``, ``alpha`` (lists over knots or intervals)."""

    def __init__(self, task: Task):
        self.task = task
        self.phases: PhaseSchedule = task.phases
        self.variables = Variables()
        self.constraints = Constraints()
        self._parameters: list[tuple[str, ca.SX, Callable[[Task], np.ndarray]]] = []
        self._functions: dict[str, ca.Function] = {}
        self.gap_assignments = assign_gaps(task)
        self._declare()
        self._dynamics()
        self._contact_and_limb()
        self._clearance()
        self._task_extras()
        self.objective = self._objective()

    # -- symbolic building blocks, traced once and inlined at every knot ---------------------
    def _function(self, name: str, builder: Callable, sizes: tuple[int, ...]) -> ca.Function:
        """An SX Function of column arguments built once; calling it on SX inlines it in C++,
        which is much faster than re-tracing the Python expression at every knot."""
        if name not in self._functions:
            args = [ca.SX.sym(f"a{i}", n) for i, n in enumerate(sizes)]
            outputs = builder(*args)
            outputs = list(outputs) if isinstance(outputs, (tuple, list)) else [outputs]
            self._functions[name] = ca.Function(name, args, outputs)
        return self._functions[name]

    def _envelope(self, xy, dilation: float):
        name = f"envelope_{int(round(dilation * 1e6))}"  # CasADi names: letters, digits, _
        return self._function(name, lambda p: self.task.terrain.envelope(p, dilation), (2,))(xy)

    def _surface(self, xy):
        return self._function("surface", self.task.terrain.surface, (2,))(xy)

    # -- parameters: what may change between solves of one structure -------------------------
    def _parameter(self, name: str, size: int) -> ca.SX:
        """A named NLP parameter (initial state, goal orientation) and how a task fills it."""
        sym = ca.SX.sym(name, size)
        section, key = ("goal", "orientation") if name == "goal_orientation" else (
            "initial", name.removeprefix("initial_"))
        self._parameters.append((name, sym, lambda task, s=section, k=key:
                                 np.asarray(getattr(getattr(task, s), k), float)))
        return sym

    def parameter_vector(self) -> ca.SX:
        return ca.vertcat(*[sym for _, sym, _ in self._parameters])

    def parameter_values(self, task: Task) -> np.ndarray:
        """Numeric parameters of `task` (same structure as the one this was built for)."""
        return np.concatenate([read(task) for _, _, read in self._parameters])

    def bounds(self, task: Task) -> tuple[np.ndarray, np.ndarray]:
        """Variable bounds for `task`: the structural ones plus (c), c_N = c_f."""
        lower, upper = self.variables.bounds()
        block = self.variables.blocks["com"]
        last = block.start + (block.shape[0] - 1) * 3
        lower, upper = lower.copy(), upper.copy()
        lower[last:last + 3] = task.goal.com
        upper[last:last + 3] = task.goal.com
        return lower, upper

    # -- variables ---------------------------------------------------------------------------
    def _declare(self) -> None:
        t, ph, V = self.task, self.phases, self.variables
        r, s = t.robot, t.schedule
        n_int = ph.n_intervals
        xy_lo, xy_hi = self._xy_bounds()
        lo3 = [xy_lo[0], xy_lo[1], -ca.inf]
        hi3 = [xy_hi[0], xy_hi[1], ca.inf]
        self.com_vars = V.add("com", n_int, 3, lo3, hi3)
        # unit by the Cayley update; a loose box on the components steadies IPOPT's iterates
        bound = t.formulation.quaternion_component_bound
        self.quat_vars = V.add("quat", n_int, 4, -bound, bound)
        self.beta = V.add("beta", n_int, 3, -ca.inf, ca.inf)
        self.dt = V.add("dt", n_int, 1, s.dt_min, s.dt_max)
        self.gamma = V.add("gamma", len(ph.contact_set), _N_RAYS, 0.0, r.force_gain_max)
        self.stance = V.add("stance", len(ph.contact_phases), 3, lo3, hi3)
        self.flight_foot = V.add("flight_foot", len(ph.flight_set), 3, lo3, hi3)
        self.limb_velocity = V.add("limb_velocity", len(ph.flight_intervals), 3, -ca.inf, ca.inf)

        c0 = self._parameter("initial_com", 3)
        q0 = self._parameter("initial_orientation", 4)
        self.com = [c0] + self.com_vars
        self.quat = [q0] + self.quat_vars
        self.alpha = [Q.cayley(b) for b in self.beta]
        flight_index = {k: i for i, k in enumerate(ph.flight_set)}
        self.foot = [self.stance[ph.stance_of_knot[k]] if ph.stance_of_knot[k] is not None
                     else self.flight_foot[flight_index[k]] for k in range(ph.n_knots)]
        self.force = self._forces()

    def _xy_bounds(self) -> tuple[list[float], list[float]]:
        extent = self.task.terrain.extent()
        if extent is None:
            return [-ca.inf, -ca.inf], [ca.inf, ca.inf]
        m = self.task.formulation.height_map.map_margin
        x0, x1, y0, y1 = self.task.terrain.valid_extent()
        return [x0 + m, y0 + m], [x1 - m, y1 - m]

    def _forces(self) -> list:
        """(f) eq. (4): f_k = m g Σ γ_i (n + μ t_i) at contact knots, zero elsewhere."""
        t, ph = self.task, self.phases
        mu, weight = t.robot.friction_coefficient, t.robot.weight
        frames = []
        for r in self.stance:
            n, t1, t2 = t.terrain.normal_frame(r[:2])
            frames.append([n + mu * t1, n - mu * t1, n + mu * t2, n - mu * t2])
        gamma_index = {k: i for i, k in enumerate(ph.contact_set)}
        zero = ca.DM.zeros(3, 1)
        out = []
        for k in range(ph.n_knots):
            if k not in gamma_index:
                out.append(zero)
                continue
            rays = frames[ph.stance_of_knot[k]]
            g = self.gamma[gamma_index[k]]
            out.append(weight * sum(g[i] * rays[i] for i in range(_N_RAYS)))
        return out

    # -- (a), (b): dynamics ------------------------------------------------------------------
    def _dynamics(self) -> None:
        t, C = self.task, self.constraints
        r = t.robot
        m, g, inertia = r.mass, r.gravity, r.inertia_diagonal
        i_max = float(inertia.max())
        split = t.formulation.impulse_split
        n_int = self.phases.n_intervals
        c, q, p, f, h = self.com, self.quat, self.foot, self.force, self.dt
        left_f, right_f, left_t, right_t = [], [], [], []
        impulses = self._function(
            "interval_impulses",
            lambda qa, qb, ca_, cb, pa, pb, fa, fb, hk: (
                *I.force_impulses(fa, fb, hk, split),
                *I.torque_impulses(qa, qb, ca_, cb, pa, pb, fa, fb, hk, m, g, split)),
            (4, 4, 3, 3, 3, 3, 3, 3, 1))
        update = self._function("quaternion_update", lambda qa, qb, b: qb - Q.multiply(
            qa, Q.cayley(b)), (4, 4, 3))
        for k in range(n_int):
            fm, fp, tm, tp = impulses(q[k], q[k + 1], c[k], c[k + 1], p[k], p[k + 1], f[k],
                                      f[k + 1], h[k])
            left_f.append(fm)
            right_f.append(fp)
            left_t.append(tm)
            right_t.append(tp)
            C.add("quaternion_update", update(q[k], q[k + 1], self.beta[k]), 0.0, 0.0, k)
        # (13): m ċ_0 = p⁺_0
        v0 = self._parameter("initial_velocity", 3)
        C.add("translation_initial", v0 - I.translational_momentum_after(
            m, g, c[0], c[1], h[0], left_f[0]) / m, 0.0, 0.0, 0)
        # (12): p⁻_k = p⁺_k
        del_translation = self._function(
            "translation_del", lambda cp, ck, cn, hp, hk, fp, fm: (
                I.translational_momentum_before(m, g, cp, ck, hp, fp)
                - I.translational_momentum_after(m, g, ck, cn, hk, fm)) / m,
            (3, 3, 3, 1, 1, 3, 3))
        for k in range(1, n_int):
            C.add("translation", del_translation(c[k - 1], c[k], c[k + 1], h[k - 1], h[k],
                                                 right_f[k - 1], left_f[k]), 0.0, 0.0, k)
        # (16): I ω_0 + F⁻_0 = P⁺(α_0, h_0)
        w0 = inertia * self._parameter("initial_angular_velocity", 3)
        C.add("rotation_initial", (w0 + left_t[0] - I.body_momentum_after(
            inertia, self.alpha[0], h[0])) / i_max, 0.0, 0.0, 0)
        # (14), corrected: P⁺(α_k) = P⁻(α_{k-1}) + F⁺_{k-1} + F⁻_k
        del_rotation = self._function(
            "rotation_del", lambda bp, bk, hp, hk, tp, tm: (
                I.body_momentum_before(inertia, Q.cayley(bp), hp) + tp
                - I.body_momentum_after(inertia, Q.cayley(bk), hk) + tm) / i_max,
            (3, 3, 1, 1, 3, 3))
        for k in range(1, n_int):
            C.add("rotation", del_rotation(self.beta[k - 1], self.beta[k], h[k - 1], h[k],
                                           right_t[k - 1], left_t[k]), 0.0, 0.0, k)
        # rotation aliasing (NOTES trap 2): at most max_turn_per_interval per interval
        bound = math.tan(t.schedule.max_turn_per_interval / 4.0) ** 2
        for k, b in enumerate(self.beta):
            C.add("turn_per_interval", ca.dot(b, b), -ca.inf, bound, k)
        self.impulses = (left_f, right_f, left_t, right_t)

    # -- (d), (e), (h): contact, limb kinematics, kinematic box ------------------------------
    def _contact_and_limb(self) -> None:
        t, ph, C = self.task, self.phases, self.constraints
        clearance = t.formulation.clearance
        for i, r in enumerate(self.stance):  # (d) eq. (2) at the landing knots
            C.add("foot_on_terrain", r[2] - self._surface(r[:2]), 0.0, 0.0,
                  ph.contact_phases[i].start)
            # land where the terrain's ρ-neighbourhood is no higher (between-knot clearance)
            C.add("landing_flatness", self._envelope(r[:2], clearance.foot_dilation)
                  - self._surface(r[:2]), -ca.inf, clearance.landing_flatness,
                  ph.contact_phases[i].start)
        for j, k in enumerate(ph.flight_intervals):  # (e) eq. (3)
            C.add("foot_kinematics", self.foot[k + 1] - self.foot[k]
                  - self.limb_velocity[j] * self.dt[k], 0.0, 0.0, k)
        lower, upper = t.robot.box_lower, t.robot.box_upper
        relative = self._function("leg_in_body", lambda qk, pk, ck: Q.rotate_inverse(qk, pk - ck),
                                  (4, 3, 3))
        for k in range(ph.n_knots):  # (h) eq. (6), also at knot 0: the initial foot is free
            C.add("kinematic_box", relative(self.quat[k], self.foot[k], self.com[k]),
                  lower, upper, k)
        # and at every interval's midpoint of the interpolated motion (CoM and foot linear,
        # orientation by slerp), where fast turns would otherwise swing the foot out of the box
        midpoint = self._function(
            "leg_in_body_midpoint", lambda qa, b, pa, pb, ca_, cb: Q.rotate_inverse(
                Q.multiply(qa, Q.half_turn(Q.cayley(b))), (pa + pb - ca_ - cb) / 2.0),
            (4, 3, 3, 3, 3, 3))
        for k in range(ph.n_intervals):
            C.add("kinematic_box_midpoint", midpoint(self.quat[k], self.beta[k], self.foot[k],
                                                     self.foot[k + 1], self.com[k],
                                                     self.com[k + 1]), lower, upper, k)

    # -- (g) and between-knot clearance ------------------------------------------------------
    def _clearance(self) -> None:
        t, ph, C = self.task, self.phases, self.constraints
        terrain, opt = t.terrain, t.formulation.clearance
        m = opt.samples_per_interval
        rho_f, rho_b = opt.foot_dilation, opt.body_dilation
        radius = t.robot.body_radius
        fractions = [j / m for j in range(1, m)]

        def foot_clear(point, knot):
            C.add("foot_clearance", point[2] - self._envelope(point[:2], rho_f),
                  opt.foot_margin, ca.inf, knot)

        for k in ph.flight_set:  # (g) eq. (5) at flight knots, against the envelope
            foot_clear(self.foot[k], k)
        # On a flat terrain every envelope equals the terrain: samples need no spacing bound.
        spaced = not terrain.is_flat()
        for k in ph.flight_intervals:
            a, b = self.foot[k], self.foot[k + 1]
            for s in fractions:
                foot_clear(a + s * (b - a), k)
            if spaced:
                C.add("foot_sample_spacing", ca.sumsqr(b[:2] - a[:2]), -ca.inf,
                      (m * rho_f) ** 2, k)

        def body_clear(point, knot):
            C.add("body_clearance", point[2] - radius
                  - self._envelope(point[:2], radius + rho_b), opt.body_margin, ca.inf, knot)

        for k in range(1, ph.n_knots):
            body_clear(self.com[k], k)
        for k in range(ph.n_intervals):
            a, b = self.com[k], self.com[k + 1]
            for s in fractions:
                body_clear(a + s * (b - a), k)
            if spaced:
                C.add("body_sample_spacing", ca.sumsqr(b[:2] - a[:2]), -ca.inf,
                      (m * rho_b) ** 2, k)

    # -- task extras: orientation targets, final orientation, gaps ---------------------------
    def _orientation_target(self, name: str, knot: int, target) -> None:
        """q_k = target on three components (NOTES trap 5): vec(target⁻¹ ⊗ q_k) = 0, scalar >= 0."""
        error = Q.multiply(Q.conjugate(target), self.quat[knot])
        self.constraints.add(name, error[1:], 0.0, 0.0, knot)
        self.constraints.add(name + "_sign", error[0], 0.0, ca.inf, knot)

    def _task_extras(self) -> None:
        t, ph, C = self.task, self.phases, self.constraints
        q0 = self.quat[0]
        for c in t.constraints.orientation:
            knot = ph.flight_phases[c.flight_phase].knot_at(c.at)
            turn = ca.DM(Q.from_axis_angle(c.axis_vector(), c.angle))
            self._orientation_target("orientation", knot, Q.multiply(turn, q0))
        if t.goal.orientation is not None:
            goal = self._parameter("goal_orientation", 4)
            self._orientation_target("goal_orientation", ph.n_intervals, goal)
        margin = t.formulation.clearance.gap_edge_margin
        for g in self.gap_assignments:
            u = ca.DM(g.band.direction)
            for i, r in enumerate(self.stance):
                s = ca.dot(u, r[:2])
                before = i <= g.flight_phase
                if before == g.forward:
                    C.add("gap_footholds", s, -ca.inf, g.band.start - margin, ph.contact_phases[i].start)
                else:
                    C.add("gap_footholds", s, g.band.end + margin, ca.inf, ph.contact_phases[i].start)

    # -- objective ---------------------------------------------------------------------------
    def _objective(self):
        t, ph = self.task, self.phases
        w = t.cost
        total = ca.SX(0.0)
        if w.force > 0.0:
            weight = t.robot.weight
            for k in range(ph.n_knots):
                span = (self.dt[k - 1] if k > 0 else 0.0) + (self.dt[k] if k < ph.n_intervals else 0.0)
                total += w.force * ca.sumsqr(self.force[k] / weight) * span / 2.0
        if w.limb_velocity > 0.0:
            for j, k in enumerate(ph.flight_intervals):
                total += w.limb_velocity * ca.sumsqr(self.limb_velocity[j]) * self.dt[k]
        return total

    # -- outputs -----------------------------------------------------------------------------
    def output_function(self) -> ca.Function:
        """(x, p) -> (com (3, N+1), quat (4, N+1), foot (3, N+1), force (3, N+1), dt (1, N),
        force impulses F⁻, F⁺ (3, N), torque impulses F⁻, F⁺ (3, N), α (4, N)); built once."""
        if "outputs" not in self._functions:
            self._functions["outputs"] = self._outputs()
        return self._functions["outputs"]

    def _outputs(self) -> ca.Function:
        left_f, right_f, left_t, right_t = self.impulses
        return ca.Function("outputs", [self.variables.vector(), self.parameter_vector()], [
            ca.horzcat(*self.com), ca.horzcat(*self.quat), ca.horzcat(*self.foot),
            ca.horzcat(*self.force), ca.vertcat(*self.dt).T,
            ca.horzcat(*left_f), ca.horzcat(*right_f), ca.horzcat(*left_t), ca.horzcat(*right_t),
            ca.horzcat(*self.alpha)])
