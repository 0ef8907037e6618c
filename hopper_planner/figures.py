"""Figures like the paper's (matplotlib, Agg backend), as PNG, SVG or PDF, and an animation.

- snapshots: time-lapse of body box, foot, leg workspace box and terrain (Figs. 2, 4, 6), in
  3-D (equal scale on all axes) and as a side view along the direction of travel (a gap's pit
  cut off below the footholds, so the motion is not squashed by the pit's depth);
- com_height: CoM height of the plan (knots) and the simulation (Fig. 3);
- complementarity: normalised contact force and normalised foot height (Fig. 5);
- forces: the contact force components in newtons, contact phases shaded;
- quaternion: each quaternion component of plan and simulation in its own panel (Fig. 7);
- animate: a GIF of the side view — body box, leg, foot, force arrow, terrain.
"""
from __future__ import annotations

from pathlib import Path
from typing import Optional, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402
from scipy.spatial import ConvexHull  # noqa: E402

from hopper_planner import quaternion as Q  # noqa: E402
from hopper_planner.errors import HopperPlannerError  # noqa: E402
from hopper_planner.plan import Plan  # noqa: E402
from hopper_planner.simulation import Trajectory  # noqa: E402
from hopper_planner.task import Task  # noqa: E402

_FACES = [[0, 1, 3, 2], [4, 5, 7, 6], [0, 1, 5, 4], [2, 3, 7, 6], [0, 2, 6, 4], [1, 3, 7, 5]]
_DPI = 110
FORMATS = ("png", "svg", "pdf")
_MARGIN = 0.6        # m of terrain drawn around the CoM path
_BELOW = 0.3         # m of ground shown under the lowest foot position in the side view
_TICKS = 4           # at most this many ticks per 3-D axis (more overlap)
_SHADE = "0.85"      # grey of contact phases
_GIF_FPS = 20


def _box_corners(center: np.ndarray, quat: np.ndarray, half: np.ndarray,
                 offset: Optional[np.ndarray] = None) -> np.ndarray:
    """World corners (8, 3) of a box with half sizes `half`, centred at `offset` in the body frame."""
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    local = signs * half + (0.0 if offset is None else offset)
    return center + Q.rotate(np.broadcast_to(quat, (8, 4)), local)


def _snapshot_knots(plan: Plan, count: int) -> np.ndarray:
    return np.unique(np.linspace(0, plan.n_knots - 1, count).round().astype(int))


def _travel_axis(plan: Plan) -> int:
    """0 or 1: the horizontal axis along which the CoM travels most."""
    return int(np.argmax(np.abs(plan.com[-1, :2] - plan.com[0, :2])))


def equal_limits(points: np.ndarray) -> np.ndarray:
    """Axis limits (3, 2) of one common range about the centre of `points` (M, 3): equal
    scale on x, y and z when the 3-D box aspect is 1:1:1."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    half = 0.5 * float(np.max(hi - lo))
    centre = 0.5 * (lo + hi)
    return np.stack([centre - half, centre + half], axis=1)


def contact_spans(plan: Plan) -> list[tuple[float, float]]:
    """(start, end) times of the contact phases: runs of knots with the foot on the ground."""
    spans, start = [], None
    for k, on in enumerate(plan.contact):
        if on and start is None:
            start = k
        if start is not None and (not on or k == plan.n_knots - 1):
            end = k if on else k - 1
            spans.append((float(plan.t[start]), float(plan.t[end])))
            start = None
    return spans


def side_view_floor(task: Task, plan: Plan) -> float:
    """The lowest height the side view shows: _BELOW under the lowest of the foot path and
    the terrain next to the footholds; a pit deeper than that is cut off."""
    held = plan.foot[plan.contact, 2]
    lowest = min(float(plan.foot[:, 2].min()), float(held.min()) if held.size else 0.0)
    return lowest - _BELOW


def _section(task: Task, plan: Plan, axis: int, samples: int = 2000):
    """The terrain along the travel axis through the start: (s (M,), height (M,))."""
    lo = plan.com[:, axis].min() - _MARGIN
    hi = plan.com[:, axis].max() + _MARGIN
    line = np.linspace(lo, hi, samples)
    xy = np.zeros((line.size, 2))
    xy[:, axis] = line
    xy[:, 1 - axis] = plan.com[0, 1 - axis]
    return line, task.terrain.height(xy)


def snapshots_figure(task: Task, plan: Plan, count: int = 12):
    """The snapshot figure (a matplotlib Figure; the caller saves and closes it)."""
    robot = task.robot
    knots = _snapshot_knots(plan, count)
    axis = _travel_axis(plan)
    fig = plt.figure(figsize=(13, 6))
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    ax2 = fig.add_subplot(1, 2, 2)
    lo = plan.com[:, :2].min(axis=0) - _MARGIN
    hi = plan.com[:, :2].max(axis=0) + _MARGIN
    gx, gy = np.meshgrid(np.linspace(lo[0], hi[0], 40), np.linspace(lo[1], hi[1], 120))
    floor = side_view_floor(task, plan)
    gz = np.maximum(task.terrain.height(np.stack([gx, gy], axis=-1)), floor)
    ax3.plot_surface(gx, gy, gz, color="tan", alpha=0.35, linewidth=0)
    half = robot.body_half_extents
    box_half = np.asarray(robot.kinematic_box_size) / 2.0
    colors = plt.cm.viridis(np.linspace(0.0, 1.0, knots.size))
    for color, k in zip(colors, knots):
        body = _box_corners(plan.com[k], plan.quat_wxyz[k], half)
        leg = _box_corners(plan.com[k], plan.quat_wxyz[k], box_half, robot.box_center)
        ax3.add_collection3d(Poly3DCollection([body[f] for f in _FACES], facecolor="red",
                                              edgecolor="darkred", alpha=0.25, linewidths=0.5))
        ax3.add_collection3d(Poly3DCollection([leg[f] for f in _FACES], facecolor="lightgray",
                                              edgecolor="gray", alpha=0.12, linewidths=0.3))
        ax3.plot(*np.stack([plan.com[k], plan.foot[k]]).T, color="k", linewidth=0.8)
        ax3.scatter(*plan.foot[k], color="k", s=10)
        outline = body[:, [axis, 2]]
        hull = outline[ConvexHull(outline).vertices]
        ax2.fill(hull[:, 0], hull[:, 1], facecolor=color, edgecolor="darkred", alpha=0.35,
                 linewidth=0.8)
        ax2.plot([plan.com[k, axis], plan.foot[k, axis]], [plan.com[k, 2], plan.foot[k, 2]],
                 color=color, linewidth=0.7)
    ax3.plot(*plan.com.T, color="red", linewidth=1.0)
    ax3.plot(*plan.foot.T, color="black", linewidth=0.8)
    limits = equal_limits(np.concatenate([plan.com + half.max(), plan.com - half.max(), plan.foot,
                                          np.stack([gx.ravel(), gy.ravel(), gz.ravel()], 1)]))
    for set_lim, (a, b) in zip((ax3.set_xlim, ax3.set_ylim, ax3.set_zlim), limits):
        set_lim(a, b)
    ax3.set_box_aspect((1.0, 1.0, 1.0))
    for which in (ax3.xaxis, ax3.yaxis, ax3.zaxis):
        which.set_major_locator(MaxNLocator(_TICKS))
    ax3.set_xlabel("x (m)")
    ax3.set_ylabel("y (m)")
    ax3.set_zlabel("z (m)")
    ax3.set_title("3-D, equal scale")
    line, ground = _section(task, plan, axis)
    ax2.fill_between(line, np.maximum(ground, floor), floor, color="tan", alpha=0.6)
    ax2.plot(plan.com[:, axis], plan.com[:, 2], "r.-", linewidth=0.8, markersize=3, label="CoM")
    ax2.plot(plan.foot[:, axis], plan.foot[:, 2], "k.-", linewidth=0.8, markersize=3, label="foot")
    ax2.set_ylim(floor, max(float(plan.com[:, 2].max()) + half.max() + 0.2, floor + 1.0))
    ax2.set_aspect("equal")
    ax2.set_xlabel(f"{'xy'[axis]} (m)")
    ax2.set_ylabel("z (m)")
    ax2.legend(loc="upper left")
    ax2.set_title("side view" + (" (the pit continues below)" if ground.min() < floor else ""))
    fig.suptitle(f"{plan.task}: {knots.size} snapshots over {plan.t[-1]:.2f} s")
    fig.tight_layout()
    return fig


def _save(fig, path: Path, formats: Sequence[str]) -> list[Path]:
    """Save `fig` as path.<format> for each format; close it; the paths written."""
    out = []
    for fmt in formats:
        target = path.with_suffix("." + fmt)
        fig.savefig(target, dpi=_DPI)
        out.append(target)
    plt.close(fig)
    return out


def _time_figure(title: str, ylabel: str, draw, legend: dict, spans=()):
    """A figure of curves over time: `draw(ax)` plots them over shaded contact `spans`."""
    fig, ax = plt.subplots(figsize=(7.5, 4))
    for i, (a, b) in enumerate(spans):
        ax.axvspan(a, b, color=_SHADE, zorder=0, label="contact" if i == 0 else None)
    draw(ax)
    ax.set_xlabel("t (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(**legend)
    fig.tight_layout()
    return fig


def com_height(plan: Plan, sim: Trajectory):
    def draw(ax):
        ax.plot(sim.t, sim.com[:, 2], color="tab:blue", label="simulation (forces at the foot)")
        ax.plot(plan.t, plan.com[:, 2], "r.--", markersize=4, linewidth=0.8, label="plan (knots)")
    return _time_figure(f"{plan.task}: CoM height", "CoM z (m)", draw, {}, contact_spans(plan))


def complementarity(task: Task, plan: Plan):
    # height above the terrain, not counting drops below the lowest foothold (a gap's floor)
    floor = np.maximum(task.terrain.height(plan.foot[:, :2]), plan.foot[plan.contact, 2].min())
    height = plan.foot[:, 2] - floor
    force = np.linalg.norm(plan.force, axis=1)

    def draw(ax):
        ax.plot(plan.t, force / max(force.max(), 1e-12), "b.-", label="|f| / max |f|")
        ax.plot(plan.t, height / max(height.max(), 1e-12), "g.-", label="foot height / max")
    return _time_figure(f"{plan.task}: complementarity of force and foot height", "normalised",
                        draw, {}, contact_spans(plan))


def forces(task: Task, plan: Plan):
    """The contact force (N, world) at the knots, linear in between as planned; the weight
    for scale; contact phases shaded."""
    def draw(ax):
        for i, name in enumerate("xyz"):
            ax.plot(plan.t, plan.force[:, i], ".-", color=f"C{i}", markersize=3,
                    linewidth=1.0, label=f"f{name}")
        ax.axhline(task.robot.weight, color="k", linestyle=":", linewidth=0.8, label="m g")
    return _time_figure(f"{plan.task}: contact force", "force (N)", draw,
                        {"ncol": 5, "fontsize": 8}, contact_spans(plan))


def quaternion(plan: Plan, sim: Trajectory):
    sim_q = sim.quat_wxyz.copy()
    plan_q = plan.quat_wxyz.copy()
    # one sign per sample, matched to the plan, so that q and -q do not jump in the plot
    ref = np.array([plan_q[np.searchsorted(plan.t, t).clip(0, plan.n_knots - 1)] for t in sim.t])
    sim_q[np.sum(sim_q * ref, axis=1) < 0] *= -1
    fig, axes = plt.subplots(2, 2, figsize=(9, 5.5), sharex=True)
    for i, (ax, name) in enumerate(zip(axes.ravel(), "wxyz")):
        for a, b in contact_spans(plan):
            ax.axvspan(a, b, color=_SHADE, zorder=0)
        ax.plot(sim.t, sim_q[:, i], color=f"C{i}", label="simulation")
        ax.plot(plan.t, plan_q[:, i], "k.", markersize=3, label="plan (knots)")
        ax.set_ylabel(f"q_{name}")
        ax.set_ylim(-1.05, 1.05)
    axes[0, 0].legend(fontsize=8)
    for ax in axes[1]:
        ax.set_xlabel("t (s)")
    fig.suptitle(f"{plan.task}: orientation (contact phases shaded)")
    fig.tight_layout()
    return fig


def write_all(task: Task, plan: Plan, sim: Trajectory, folder: Path,
              formats: Sequence[str] = ("png",)) -> list[Path]:
    """Write the five figures for one plan in each of `formats`; returns their paths."""
    bad = [f for f in formats if f not in FORMATS]
    if bad or not formats:
        raise HopperPlannerError(f"figure formats must be among {', '.join(FORMATS)}, got "
                                 f"{', '.join(formats) or 'none'}")
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    figures = {"snapshots": snapshots_figure(task, plan), "com_height": com_height(plan, sim),
               "complementarity": complementarity(task, plan), "forces": forces(task, plan),
               "quaternion": quaternion(plan, sim)}
    out = []
    for name, fig in figures.items():
        out += _save(fig, folder / f"{plan.task}_{name}", formats)
    return out


def animate(task: Task, plan: Plan, path: Path, fps: int = _GIF_FPS) -> int:
    """A GIF of the maneuver in the side view: body box, leg, foot, contact-force arrow and
    terrain, sampled from the plan's dense motion (dense.py) at `fps`; returns the frames."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    from hopper_planner import dense

    motion = dense.sample_at_rate(plan, task.robot, float(fps))
    axis = _travel_axis(plan)
    half = task.robot.body_half_extents
    floor = side_view_floor(task, plan)
    line, ground = _section(task, plan, axis)
    scale = 0.5 / max(float(np.linalg.norm(plan.force, axis=1).max()), 1e-9)  # m per N
    fig, ax = plt.subplots(figsize=(8, 4.5))
    ax.fill_between(line, np.maximum(ground, floor), floor, color="tan", alpha=0.6)
    ax.plot(plan.com[:, axis], plan.com[:, 2], color="r", linewidth=0.5, alpha=0.5)
    body = ax.fill([0, 0], [0, 0], facecolor="red", edgecolor="darkred", alpha=0.5)[0]
    (leg,) = ax.plot([], [], color="k", linewidth=1.2)
    (foot,) = ax.plot([], [], "ko", markersize=5)
    arrow = ax.quiver([0.0], [0.0], [0.0], [0.0], angles="xy", scale_units="xy", scale=1.0,
                      color="tab:blue", width=0.006)
    stamp = ax.text(0.02, 0.95, "", transform=ax.transAxes, va="top")
    ax.set_xlim(line[0], line[-1])
    ax.set_ylim(floor, max(float(plan.com[:, 2].max()) + half.max() + 0.3, floor + 1.0))
    ax.set_aspect("equal")
    ax.set_xlabel(f"{'xy'[axis]} (m)")
    ax.set_ylabel("z (m)")
    ax.set_title(f"{plan.task}: {plan.t[-1]:.2f} s (force arrow {scale:.1e} m/N)")
    fig.tight_layout()

    def frame(i: int):
        corners = _box_corners(motion.com[i], motion.quat_wxyz[i], half)[:, [axis, 2]]
        body.set_xy(corners[ConvexHull(corners).vertices])
        leg.set_data([motion.com[i, axis], motion.foot[i, axis]],
                     [motion.com[i, 2], motion.foot[i, 2]])
        foot.set_data([motion.foot[i, axis]], [motion.foot[i, 2]])
        arrow.set_offsets([[motion.foot[i, axis], motion.foot[i, 2]]])
        arrow.set_UVC([motion.force[i, axis] * scale], [motion.force[i, 2] * scale])
        stamp.set_text(f"t = {motion.t[i]:.2f} s")
        return body, leg, foot, arrow, stamp

    frames = motion.t.size
    FuncAnimation(fig, frame, frames=frames, blit=False).save(
        str(path), writer=PillowWriter(fps=fps))
    plt.close(fig)
    return frames
