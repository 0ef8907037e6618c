"""The shipped tasks (the paper's Cases 1-3) solved from the automatic initial guess.

Residuals are recomputed here from the plan's knot arrays with an independent numpy writing of
eqs. (3), (4), (6), (12)-(16) in the ``linear`` impulse split, not taken from the solver."""
import numpy as np
import pytest

from hopper_planner import quaternion as Q
from hopper_planner.validation import interpolate
from conftest import SHIPPED

TOL = 5e-5


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_task_converges_within_tolerance(solved, name):
    task, plan = solved[name]
    assert plan.solver.success, plan.solver.message
    assert plan.solver.max_violation <= TOL
    assert task.solver.constraint_tolerance == TOL
    assert plan.n_knots == task.phases.n_knots


def _independent_residuals(task, plan):
    """Largest residual of each equation group, scaled as the NLP scales them."""
    m, g, inertia = task.robot.mass, task.robot.gravity, task.robot.inertia_diagonal
    c, q, p, f, h = plan.com, plan.quat_wxyz, plan.foot, plan.force, plan.dt
    up = np.array([0.0, 0.0, 1.0])
    n = h.size
    alpha = np.array([Q.multiply(Q.conjugate(q[k]), q[k + 1]) for k in range(n)])

    def p_plus(a, hk):
        iv = inertia * a[1:]
        return 2.0 / hk * (a[0] * iv + np.cross(a[1:], iv))

    def p_minus(a, hk):
        iv = inertia * a[1:]
        return 2.0 / hk * (a[0] * iv - np.cross(a[1:], iv))

    def rot_t(qk, v):  # R(q)ᵀ v
        return Q.rotation_matrix(qk).T @ v

    lf = [h[k] * (f[k] / 3 + f[k + 1] / 6) for k in range(n)]
    rf = [h[k] * (f[k] / 6 + f[k + 1] / 3) for k in range(n)]
    lt, rt = [], []
    for k in range(n):
        acc = (f[k] + f[k + 1]) / m - 2 * g * up
        c_mid = (c[k] + c[k + 1]) / 2 - h[k] ** 2 / 16 * acc
        tau_mid = np.cross((p[k] + p[k + 1]) / 2 - c_mid, (f[k] + f[k + 1]) / 2)
        tau_a, tau_b = np.cross(p[k] - c[k], f[k]), np.cross(p[k + 1] - c[k + 1], f[k + 1])
        lt.append(rot_t(q[k], h[k] / 6 * (tau_a + 2 * tau_mid)))
        rt.append(rot_t(q[k + 1], h[k] / 6 * (2 * tau_mid + tau_b)))
    v0 = np.asarray(task.initial.velocity)
    w0 = np.asarray(task.initial.angular_velocity)
    res = {
        "eq13": np.abs(m * v0 + m / h[0] * (c[0] - c[1]) - h[0] / 2 * m * g * up + lf[0]).max() / m,
        "eq16": np.abs(inertia * w0 + lt[0] - p_plus(alpha[0], h[0])).max() / inertia.max(),
        "eq12": max(np.abs(m / h[k - 1] * (c[k] - c[k - 1]) + m / h[k] * (c[k] - c[k + 1])
                           - (h[k - 1] + h[k]) / 2 * m * g * up + rf[k - 1] + lf[k]).max()
                    for k in range(1, n)) / m,
        "eq14": max(np.abs(p_minus(alpha[k - 1], h[k - 1]) + rt[k - 1] + lt[k]
                           - p_plus(alpha[k], h[k])).max() for k in range(1, n)) / inertia.max(),
    }
    ph = task.phases
    res["eq2_on_terrain"] = max(abs(p[k, 2] - task.terrain.height(p[k, :2][None])[0])
                                for k in ph.landing_set)
    res["initial_state"] = max(np.abs(c[0] - task.initial.com).max(),
                               np.abs(q[0] - task.initial.orientation).max())
    res["final_com"] = np.abs(c[-1] - task.goal.com).max()
    box = [np.maximum(task.robot.box_lower - rot_t(q[k], p[k] - c[k]),
                      rot_t(q[k], p[k] - c[k]) - task.robot.box_upper).max() for k in range(n + 1)]
    res["eq6_box"] = max(0.0, max(box))
    # eq. (4): the force lies in the pyramid spanned by n ± μ t1, n ± μ t2 (flat ground here
    # or the ridge/gap floor: the contact locations are on flat parts)
    mu = task.robot.friction_coefficient
    pyramid = [np.abs(fk[0]) + np.abs(fk[1]) - mu * fk[2] for fk in f]
    res["eq4_cone"] = max(0.0, max(pyramid)) / task.robot.weight
    res["dt_bounds"] = max(0.0, (task.schedule.dt_min - h).max(), (h - task.schedule.dt_max).max())
    # contact knots keep the foot still, flight knots carry no force
    stance = [k for k in range(n) if plan.contact[k] and plan.contact[k + 1]]
    res["foot_fixed_in_contact"] = max(np.abs(p[k + 1] - p[k]).max() for k in stance)
    flight = [k for k in range(n + 1) if not plan.contact[k]]
    res["no_force_in_flight"] = np.abs(f[flight]).max() / task.robot.weight
    return res


@pytest.mark.parametrize("name", SHIPPED)
def test_residuals_recomputed_independently(solved, name):
    task, plan = solved[name]
    res = _independent_residuals(task, plan)
    bad = {k: v for k, v in res.items() if not v <= TOL}
    assert not bad, bad


@pytest.mark.parametrize("name", SHIPPED)
def test_clearance_between_knots_against_sharp_terrain(solved, name):
    """Sampled 50 times per interval, foot and body box never enter the sharp terrain."""
    task, plan = solved[name]
    dense = interpolate(plan, 50)
    foot_clearance = dense.foot[:, 2] - task.terrain.height(dense.foot[:, :2])
    assert foot_clearance.min() >= -1e-6
    corners = task.robot.body_corners()
    world = dense.com[:, None, :] + Q.rotate(dense.quat[:, None, :], corners[None])
    assert (world[..., 2] - task.terrain.height(world[..., :2])).min() > 0.0


def test_obstacle_plan_clears_the_ridge(solved):
    task, plan = solved["obstacle"]
    ridge = task.terrain.features[0]
    dense = interpolate(plan, 200)
    over = np.abs(dense.foot[:, 1] - ridge.center) < 0.01
    assert over.any(), "the foot never passes the ridge"
    assert np.all(dense.foot[over, 2] >= ridge.height - 0.01 * 2 * ridge.height / ridge.span)
    before = plan.foot[plan.contact, 1] < ridge.center - ridge.span / 2
    after = plan.foot[plan.contact, 1] > ridge.center + ridge.span / 2
    assert np.all(before | after)  # every foothold is off the ridge
    assert before.any() and after.any()


def test_gap_plan_never_puts_the_foot_in_the_gap(solved):
    task, plan = solved["gap"]
    gap = task.terrain.features[0]
    margin = task.formulation.clearance.gap_edge_margin
    holds = plan.foot[plan.contact, 1]
    assert np.all((holds <= gap.start - margin + 1e-6) | (holds >= gap.end + margin - 1e-6))
    dense = interpolate(plan, 200)
    assert dense.foot[:, 2].min() >= -1e-6  # never below the ground level, let alone in it
    inside = (dense.foot[:, 1] > gap.start) & (dense.foot[:, 1] < gap.end)
    assert inside.any() and dense.foot[inside, 2].min() > 0.0


def test_somersault_turns_through_pi_about_x(solved):
    task, plan = solved["somersault"]
    flight = task.phases.flight_phases[0]
    mid = flight.knot_at("middle")
    q0 = np.asarray(task.initial.orientation)
    target = Q.multiply(Q.from_axis_angle([1.0, 0.0, 0.0], np.pi), q0)
    assert Q.angle_between(plan.quat_wxyz[mid], target) < 1e-3
    # the turn is real, not aliased: accumulate the per-interval turns about world x
    rel = np.array([Q.log(Q.multiply(plan.quat_wxyz[k + 1], Q.conjugate(plan.quat_wxyz[k])))
                    for k in range(plan.n_knots - 1)])
    turned = np.abs(np.cumsum(rel[:, 0]))
    assert turned[mid - 1] == pytest.approx(np.pi, abs=1e-3)
    assert np.abs(rel[:, 1:]).max() < 0.05  # about x, not another axis
    assert np.max(np.linalg.norm(rel, axis=1)) <= task.schedule.max_turn_per_interval + 1e-6


def test_force_cost_picks_a_gentler_feasible_plan(solved, planner):
    """The objective's force term (the paper's future work) lowers the force it weighs."""
    import dataclasses

    task, plain = solved["gap"]
    weighted = planner.plan(task.replace(cost=dataclasses.replace(task.cost, force=1.0)))
    assert weighted.solver.success, weighted.solver.message

    def effort(plan):
        f2 = np.sum((plan.force / task.robot.weight) ** 2, axis=1)
        return float(np.sum((f2[:-1] + f2[1:]) / 2 * plan.dt))

    assert weighted.solver.objective > 0.0 and plain.solver.objective == 0.0
    assert effort(weighted) < effort(plain)


def test_failed_ipopt_status_is_reported_with_the_largest_violation(solved):
    """Whatever IPOPT returns short of success (here a restoration failure) becomes a failed
    plan whose message names the status and the worst constraint."""
    from hopper_planner.formulation import Formulation
    from hopper_planner.initial_guess import build_initial_guess
    from hopper_planner.planner import extract_plan
    from hopper_planner.solver import SolveOutcome
    import casadi as ca

    task, _ = solved["gap"]
    form = Formulation(task)
    x0 = build_initial_guess(form, task)
    g = ca.Function("g", [form.variables.vector(), form.parameter_vector()],
                    [form.constraints.vector()])(x0, form.parameter_values(task))
    outcome = SolveOutcome(x=x0, g=np.asarray(g).ravel(), status="Restoration_Failed",
                           ipopt_success=False, iterations=17, solve_time_s=0.1, objective=0.0,
                           stopped=False)
    plan = extract_plan(form, task, outcome, build_time=0.5)
    assert not plan.solver.success
    assert "Restoration_Failed" in plan.solver.message
    assert plan.solver.max_violation > 1e-3 and plan.solver.worst_constraint in plan.solver.message
