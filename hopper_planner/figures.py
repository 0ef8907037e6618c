"""Figures like the paper's, as PNG files (matplotlib, Agg backend).

- snapshots: time-lapse of body box, foot, leg workspace box and terrain (Figs. 2, 4, 6),
  in 3-D and as a side view along the direction of travel;
- com_height: CoM height of the plan (knots, linearly interpolated) and the simulation (Fig. 3);
- complementarity: normalised contact force and normalised foot height (Fig. 5);
- quaternion: quaternion components of plan and simulation (Fig. 7).
"""
from __future__ import annotations

from pathlib import Path
from typing import Optional

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402
from scipy.spatial import ConvexHull  # noqa: E402

from hopper_planner import quaternion as Q  # noqa: E402
from hopper_planner.plan import Plan  # noqa: E402
from hopper_planner.simulation import Trajectory  # noqa: E402
from hopper_planner.task import Task  # noqa: E402

_FACES = [[0, 1, 3, 2], [4, 5, 7, 6], [0, 1, 5, 4], [2, 3, 7, 6], [0, 2, 6, 4], [1, 3, 7, 5]]
_DPI = 110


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


def snapshots(task: Task, plan: Plan, path: Path, count: int = 12) -> None:
    robot = task.robot
    knots = _snapshot_knots(plan, count)
    axis = _travel_axis(plan)
    fig = plt.figure(figsize=(13, 5.5))
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    ax2 = fig.add_subplot(1, 2, 2)
    lo = plan.com[:, :2].min(axis=0) - 0.6
    hi = plan.com[:, :2].max(axis=0) + 0.6
    gx, gy = np.meshgrid(np.linspace(lo[0], hi[0], 40), np.linspace(lo[1], hi[1], 120))
    gz = task.terrain.height(np.stack([gx, gy], axis=-1))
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
    ax3.set_xlabel("x (m)")
    ax3.set_ylabel("y (m)")
    ax3.set_zlabel("z (m)")
    ax3.set_box_aspect((np.ptp(gx) + 0.1, np.ptp(gy), 2.5))
    line = np.linspace(lo[axis], hi[axis], 2000)
    xy = np.zeros((line.size, 2))
    xy[:, axis] = line
    xy[:, 1 - axis] = plan.com[0, 1 - axis]
    ax2.fill_between(line, task.terrain.height(xy), line * 0 + min(-0.3, task.terrain.height(xy).min()),
                     color="tan", alpha=0.6)
    ax2.plot(plan.com[:, axis], plan.com[:, 2], "r.-", linewidth=0.8, markersize=3, label="CoM")
    ax2.plot(plan.foot[:, axis], plan.foot[:, 2], "k.-", linewidth=0.8, markersize=3, label="foot")
    ax2.set_aspect("equal")
    ax2.set_xlabel(f"{'xy'[axis]} (m)")
    ax2.set_ylabel("z (m)")
    ax2.legend(loc="upper left")
    ax2.set_title(f"{plan.task}: side view, {knots.size} snapshots over {plan.t[-1]:.2f} s")
    fig.tight_layout()
    fig.savefig(path, dpi=_DPI)
    plt.close(fig)


def _time_plot(path: Path, title: str, ylabel: str, draw, legend: dict) -> None:
    """A figure of curves over time: `draw(ax)` plots them; saved as PNG at `path`."""
    fig, ax = plt.subplots(figsize=(7, 4))
    draw(ax)
    ax.set_xlabel("t (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(**legend)
    fig.tight_layout()
    fig.savefig(path, dpi=_DPI)
    plt.close(fig)


def com_height(plan: Plan, sim: Trajectory, path: Path) -> None:
    def draw(ax):
        ax.plot(sim.t, sim.com[:, 2], color="tab:blue", label="simulation (forces at the foot)")
        ax.plot(plan.t, plan.com[:, 2], "r.--", markersize=4, linewidth=0.8, label="plan (knots)")
    _time_plot(path, f"{plan.task}: CoM height", "CoM z (m)", draw, {})


def complementarity(task: Task, plan: Plan, path: Path) -> None:
    # height above the terrain, not counting drops below the lowest foothold (a gap's floor)
    floor = np.maximum(task.terrain.height(plan.foot[:, :2]), plan.foot[plan.contact, 2].min())
    height = plan.foot[:, 2] - floor
    force = np.linalg.norm(plan.force, axis=1)

    def draw(ax):
        ax.plot(plan.t, force / max(force.max(), 1e-12), "b.-", label="|f| / max |f|")
        ax.plot(plan.t, height / max(height.max(), 1e-12), "g.-", label="foot height / max")
    _time_plot(path, f"{plan.task}: complementarity of force and foot height", "normalised",
               draw, {})


def quaternion(plan: Plan, sim: Trajectory, path: Path) -> None:
    sim_q = sim.quat_wxyz.copy()
    plan_q = plan.quat_wxyz.copy()
    # one sign per sample, matched to the plan, so that q and -q do not jump in the plot
    ref = np.array([plan_q[np.searchsorted(plan.t, t).clip(0, plan.n_knots - 1)] for t in sim.t])
    sim_q[np.sum(sim_q * ref, axis=1) < 0] *= -1

    def draw(ax):
        for i, name in enumerate("wxyz"):
            color = f"C{i}"
            ax.plot(sim.t, sim_q[:, i], color=color, label=f"{name} simulation")
            ax.plot(plan.t, plan_q[:, i], ".", color=color, markersize=4, label=f"{name} plan")
    _time_plot(path, f"{plan.task}: orientation", "quaternion component", draw,
               {"ncol": 4, "fontsize": 7})


def write_all(task: Task, plan: Plan, sim: Trajectory, folder: Path) -> list[Path]:
    """Write the four figures for one plan; returns their paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = {name: folder / f"{plan.task}_{name}.png" for name in
             ("snapshots", "com_height", "complementarity", "quaternion")}
    snapshots(task, plan, paths["snapshots"])
    com_height(plan, sim, paths["com_height"])
    complementarity(task, plan, paths["complementarity"])
    quaternion(plan, sim, paths["quaternion"])
    return list(paths.values())
