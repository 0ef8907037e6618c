"""Command line: ``hopper-plan TASK [--out plan.json] [--validate] [--plot DIR [--format svg]]
[--animate FILE.gif] [--bag DIR]``,
``hopper-plan TASK --export-height-map FILE.npy --resolution R`` and
``hopper-validate PLAN.json [--task TASK]``.

TASK is a shipped task name (obstacle, gap, somersault) or a path to a task file. Errors in the
input print one line naming the key and exit with status 2; a failed solve exits with 1.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Optional, Sequence

import numpy as np

from hopper_planner import resources
from hopper_planner.errors import HopperPlannerError, SolveError
from hopper_planner.initial_guess import plan_fits
from hopper_planner.plan import Plan, load_plan
from hopper_planner.planner import Planner
from hopper_planner.schedule_search import concrete_task
from hopper_planner.task import Task, load_task
from hopper_planner.validation import Verdict, validate


def knots_text(per_phase) -> str:
    """'10' when every phase has 10 intervals, else '10/22/10/...'."""
    return str(per_phase[0]) if len(set(per_phase)) == 1 else "/".join(map(str, per_phase))


def summary(task: Task, plan: Plan) -> str:
    """A one-screen description of a plan."""
    ph = task.phases
    s = plan.solver
    lines = [
        f"task {task.name}: {task.schedule.steps} steps x {knots_text(ph.intervals_per_phase)} "
        f"knots per phase ({plan.n_knots} knots), {s.n_variables} variables, "
        f"{s.n_constraints} constraints",
        f"solver {s.summary()}",
        f"  {s.message}",
        f"duration {plan.t[-1]:.3f} s; phases: " + " | ".join(
            f"{'C' if p.kind == 'contact' else 'F'}{p.index} {plan.t[p.end] - plan.t[p.start]:.3f} s"
            for p in ph.phases),
        "contact locations: " + "  ".join(
            f"({plan.foot[p.start][0]:.3f}, {plan.foot[p.start][1]:.3f}, {plan.foot[p.start][2]:.3f})"
            for p in ph.contact_phases),
    ]
    clearance = plan.foot[:, 2] - task.terrain.height(plan.foot[:, :2])
    lines.append(f"peak force {np.linalg.norm(plan.force, axis=1).max():.0f} N "
                 f"({np.linalg.norm(plan.force, axis=1).max() / task.robot.weight:.2f} m g); "
                 f"CoM z in [{plan.com[:, 2].min():.3f}, {plan.com[:, 2].max():.3f}] m; "
                 f"highest foot clearance {clearance.max():.3f} m")
    lines.append(f"final CoM ({plan.com[-1][0]:.3f}, {plan.com[-1][1]:.3f}, {plan.com[-1][2]:.3f}), "
                 f"goal ({task.goal.com[0]:.3f}, {task.goal.com[1]:.3f}, {task.goal.com[2]:.3f})")
    return "\n".join(lines)


def validation_table(task_name: str, verdict: Verdict) -> str:
    """Our validation metrics beside the paper's (when the paper has the case)."""
    paper = (resources.load_yaml(resources.config_dir() / "paper_results.yaml") or {}).get(task_name)
    m = verdict.metrics
    rows = [("", "ours (forces at foot)", "ours (torques replayed)", "paper")]

    def vec(v) -> str:
        return "[" + ", ".join(f"{x:.3g}" for x in v) + "]"

    rows.append(("CoM RMSE (m)", vec(m.com_rmse), vec(m.replay_com_rmse),
                 vec(paper["com_rmse"]) if paper else "-"))
    rows.append(("max theta (rad)", f"{m.max_orientation_error:.4f}",
                 f"{m.replay_max_orientation_error:.4f}", f"{paper['theta']:.4f}" if paper else "-"))
    rows.append(("goal error (m)", f"{m.goal_error:.3g}", "", "-"))
    widths = [max(len(r[i]) for r in rows) for i in range(4)]
    table = "\n".join("  ".join(c.ljust(w) for c, w in zip(r, widths)) for r in rows)
    checks = "\n".join(f"  {'ok  ' if c.passed else 'FAIL'} {c.name}: {c.message}"
                       for c in verdict.checks)
    return f"validation: {verdict.summary().splitlines()[0]}\n{table}\nchecks:\n{checks}"


def export_height_map(task: Task, path: Path, resolution: float) -> str:
    """Write the task's sharp terrain over its start/goal box plus the crop margin as a .npy
    grid; returns the task-file lines that plan on it."""
    from hopper_planner.terrain.height_map import sample_terrain

    options = task.formulation.height_map
    ends = np.array([task.initial.com[:2], task.goal.com[:2]])
    reach = options.crop_margin + options.map_margin
    lo = np.floor((ends.min(axis=0) - reach) / resolution) * resolution
    hi = np.ceil((ends.max(axis=0) + reach) / resolution) * resolution
    grid = sample_terrain(task.terrain, resolution, (lo[0], hi[0]), (lo[1], hi[1]))
    np.save(path, grid.heights)
    rows, cols = grid.heights.shape
    return (f"height map written to {path}: {rows} x {cols} cells of {resolution} m from "
            f"({grid.origin[0]:.4f}, {grid.origin[1]:.4f})\nin a task file:\nterrain:\n"
            f"  height_map: {{file: {path.name}, resolution: {resolution}, "
            f"origin: [{grid.origin[0]:.4f}, {grid.origin[1]:.4f}]}}")


def _fail(prog: str, message: str, code: int) -> int:
    print(f"{prog}: error: {message}", file=sys.stderr)
    return code


def prepare_output(path: Path, is_dir: bool, option: str) -> None:
    """Create the folder `path` (or a file's parent) and check it is writable, before any
    solve: a missing or unwritable place is an input error (exit 2), not a traceback after
    seconds of work."""
    import os
    folder = path if is_dir else path.parent
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise HopperPlannerError(f"{option} {path}: cannot create {folder}: "
                                 f"{error.strerror or error}") from None
    if not os.access(folder, os.W_OK | os.X_OK):
        raise HopperPlannerError(f"{option} {path}: {folder} is not writable")
    if not is_dir and path.is_dir():
        raise HopperPlannerError(f"{option} {path}: is a folder, expected a file name")


def record_bag(path: Path, task: Task, plan: Plan, verdict: Optional[Verdict]) -> str:
    """The plan as planner_node would publish it, in a rosbag2 MCAP bag (needs the ROS 2
    message packages: imported only here, the core stays ROS-free)."""
    from hopper_planner.ros import common, outputs

    values = common.config_defaults("planner_node")
    counts = outputs.record_plan(str(path), task, plan, verdict, values["frame_id"],
                                 outputs.OutputOptions.from_values(values),
                                 {"task": task.name, "iterations": str(plan.solver.iterations),
                                  "solve_time_s": f"{plan.solver.solve_time_s:.3f}",
                                  "max_violation": f"{plan.solver.max_violation:.3g}"})
    return f"bag written to {path}: " + ", ".join(f"{t} ({n})" for t, n in counts.items())


EPILOG = """exit status: 0 plan found (and, with --validate, judged feasible); 1 no feasible plan
or the re-integration found it infeasible; 2 bad input (the message names the key).
task files: docs/task_files.md; shipped tasks: config/tasks/."""


def plan_main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(
        prog="hopper-plan", epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Plan a maneuver for the one-leg hopper (one NLP: body and foot motion,\n"
                    "contact forces and locations, phase timing), print its summary, and\n"
                    "optionally save, re-integrate and plot it.")
    parser.add_argument("task", help="shipped task name (%s) or a task file" %
                        ", ".join(resources.task_names()))
    parser.add_argument("--out", type=Path, help="write the plan as JSON here")
    parser.add_argument("--validate", action="store_true",
                        help="re-integrate the plan and compare with the paper")
    parser.add_argument("--plot", type=Path, metavar="DIR", help="write the figures to DIR")
    parser.add_argument("--format", default="png", metavar="FMT[,FMT]",
                        help="figure formats for --plot: png, svg, pdf, comma-separated "
                             "(default png)")
    parser.add_argument("--animate", type=Path, metavar="FILE.gif",
                        help="write an animation of the maneuver (side view: body, leg, foot, "
                             "force, terrain)")
    parser.add_argument("--bag", type=Path, metavar="DIR",
                        help="record the plan's messages, as planner_node publishes them (and the "
                             "verdict with --validate), as a rosbag2 MCAP bag in the new folder DIR")
    parser.add_argument("--warm-start", type=Path, metavar="PLAN.json",
                        help="start from this plan's knots (a plan of the same schedule, e.g. "
                             "--out of a nearby goal) instead of the task's guess")
    parser.add_argument("--export-height-map", type=Path, metavar="FILE.npy",
                        help="write the task's terrain as a gridded height map and exit")
    parser.add_argument("--resolution", type=float, default=0.05,
                        help="cell size of --export-height-map (m, default 0.05)")
    args = parser.parse_args(argv)
    planner = Planner(cache_size=1)
    try:
        return _plan_and_report(parser, args, planner)
    finally:
        # the plan's report first: a newly built problem goes to the disk cache after it
        planner.store_pending()


def _plan_and_report(parser: argparse.ArgumentParser, args: argparse.Namespace,
                     planner: Planner) -> int:
    try:
        for path, is_dir, option in ((args.out, False, "--out"), (args.plot, True, "--plot"),
                                     (args.export_height_map, False, "--export-height-map")):
            if path is not None:
                prepare_output(path, is_dir, option)
        formats = tuple(f.strip().lower() for f in args.format.split(",") if f.strip())
        if args.plot is not None:  # matplotlib (0.6 s to import) only for a run that plots
            from hopper_planner.figures import FORMATS
            if not formats or any(f not in FORMATS for f in formats):
                raise HopperPlannerError(f"--format {args.format}: choose among "
                                         f"{', '.join(FORMATS)}")
        if args.animate is not None:
            if args.animate.suffix.lower() != ".gif":
                raise HopperPlannerError(f"--animate {args.animate}: the animation is a .gif file")
            prepare_output(args.animate, False, "--animate")
        if args.bag is not None:
            if args.bag.exists():
                raise HopperPlannerError(f"--bag {args.bag}: exists already (a bag is a new folder)")
            prepare_output(args.bag, False, "--bag")
        task = load_task(args.task)
        if args.export_height_map:
            print(export_height_map(task, args.export_height_map, args.resolution))
            return 0
        warm = load_plan(args.warm_start) if args.warm_start is not None else None
        plan = planner.plan(task, store=False, warm_start=warm)
        task = concrete_task(task, plan)
    except SolveError as error:
        return _fail(parser.prog, f"no feasible plan: {error}", 1)
    except HopperPlannerError as error:
        return _fail(parser.prog, str(error), 2)
    print(summary(task, plan), flush=True)
    if warm is not None and not plan.solver.warm_start:
        print(f"--warm-start {args.warm_start}: not used ("
              + (plan_fits(task, warm) or "its solve failed; solved from the task's guess") + ")")
    if plan.schedule is not None:
        print(plan.schedule.summary())
    if args.out:
        plan.save(args.out)
        print(f"plan written to {args.out}")
    if not plan.solver.success:
        return _fail(parser.prog, f"no feasible plan: {plan.solver.message}", 1)
    verdict = None
    if args.validate or args.plot:
        verdict = validate(task, plan, task.validation)
    if args.validate:
        print(validation_table(task.name, verdict))
    if args.plot:
        from hopper_planner.figures import write_all

        for path in write_all(task, plan, verdict.simulated, args.plot, formats):
            print(f"figure {path}")
    if args.animate is not None:
        from hopper_planner.figures import animate

        frames = animate(task, plan, args.animate)
        print(f"animation {args.animate}: {frames} frames")
    if args.bag is not None:
        print(record_bag(args.bag, task, plan, verdict))
    return 0 if verdict is None or verdict.feasible or not args.validate else 1


def validate_main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="hopper-validate",
                                     description="Re-integrate a plan JSON and check it.")
    parser.add_argument("plan", type=Path)
    parser.add_argument("--task", help="task the plan was made for (default: the plan's 'task')")
    args = parser.parse_args(argv)
    try:
        plan = load_plan(args.plan)
        task = concrete_task(load_task(args.task or plan.task), plan)
        if plan.n_knots != task.phases.n_knots:
            raise HopperPlannerError(f"the plan has {plan.n_knots} knots but task {task.name} "
                                     f"has {task.phases.n_knots}")
        verdict = validate(task, plan, task.validation)
    except HopperPlannerError as error:
        return _fail(parser.prog, str(error), 2)
    print(validation_table(task.name, verdict))
    return 0 if verdict.feasible else 1


if __name__ == "__main__":
    sys.exit(plan_main())
