"""Plant each known-dangerous bug in a scratch copy of the repository, run the tests, and say
which tests catch it. Not part of CI (each bug costs a test run).

    .venv/bin/python tools/plant_bugs.py [--only NAME ...] [--json out/planted_bugs.json]

A bug is a (file, text, replacement) edit; the copy is imported ahead of the editable install
through PYTHONPATH. A bug that no test catches is printed as SURVIVED and the exit status is 1.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
FAST = ["test/test_quaternion.py", "test/test_integrators.py", "test/test_terrain.py",
        "test/test_validation.py", "test/test_planner.py", "test/test_binding.py",
        "test/test_conversions.py", "test/test_cli.py"]
ROS = ["test/test_ros_nodes.py"]


@dataclass(frozen=True)
class Bug:
    name: str
    path: str
    text: str
    replacement: str
    tests: tuple[str, ...] = tuple(FAST)
    also: tuple[tuple[str, str, str], ...] = ()  # further (path, text, replacement) edits

    def edits(self) -> list[tuple[str, str, str]]:
        return [(self.path, self.text, self.replacement), *self.also]


BUGS = [
    Bug("friction cone dropped (mu x 100 in the cone rays)",
        "hopper_planner/formulation/friction_cone.py",
        "mu = nlp.task.robot.friction_coefficient", "mu = 100.0 * nlp.task.robot.friction_coefficient"),
    Bug("between-knot clearance samples removed",
        "hopper_planner/formulation/clearance.py",
        "fractions = [j / m for j in range(m + 1)]", "fractions = [0.0, 1.0]"),
    Bug("clearance dilation not grown with the travel between knots",
        "hopper_planner/formulation/clearance.py",
        "d = opt.foot_radius + travel(a, b, opt.travel_smoothing) / m", "d = opt.foot_radius"),
    Bug("published angular velocity left in the body frame (and read back so)",
        "hopper_planner/ros/conversions.py",
        "omega_world = Q.rotate(plan.quat_wxyz, plan.omega_body)", "omega_world = plan.omega_body",
        tests=tuple(FAST + ROS),
        also=(("hopper_planner/ros/conversions.py",
               "omega_body=Q.rotate_inverse(quat, omega_w)", "omega_body=omega_w"),)),
    Bug("Cayley map with one sign flipped",
        "hopper_planner/quaternion.py",
        "return B.stack([s - 1.0, s * b1, s * b2, s * b3])",
        "return B.stack([s - 1.0, s * b1, -s * b2, s * b3])"),
    Bug("validation's box check with the full size instead of the half",
        "hopper_planner/validation.py",
        "excess = np.maximum(task.robot.box_lower - relative, relative - task.robot.box_upper)",
        "size = np.asarray(task.robot.kinematic_box_size)\n"
        "    excess = np.maximum(task.robot.box_center - size - relative, "
        "relative - task.robot.box_center - size)"),
    Bug("validation's verdict always feasible",
        "hopper_planner/validation.py",
        "return Verdict(feasible=all(c.passed for c in checks),",
        "return Verdict(feasible=True,"),
    Bug("sign of a torque term",
        "hopper_planner/integrators.py",
        "tau_a = B.cross(_sub(p_a, c_a), f_a)  # world frame",
        "tau_a = B.cross(_sub(c_a, p_a), f_a)  # world frame"),
    Bug("swapped impulse weights",
        "hopper_planner/integrators.py",
        "left = B.stack([h * (a / 3.0 + b / 6.0)", "left = B.stack([h * (a / 6.0 + b / 3.0)"),
]


def scratch_copy() -> Path:
    target = Path(tempfile.mkdtemp(prefix="planted_"))
    for item in ("hopper_planner", "config", "msg_docs", "test", "README.md", "pytest.ini",
                 "setup.py", "setup.cfg", "package.xml", "resource"):
        source = ROOT / item
        if source.is_dir():
            shutil.copytree(source, target / item, ignore=shutil.ignore_patterns("__pycache__"))
        else:
            shutil.copy2(source, target / item)
    return target


def plant(copy: Path, bug: Bug) -> None:
    for relative, old, new in bug.edits():
        path = copy / relative
        text = path.read_text()
        if text.count(old) != 1:
            raise SystemExit(f"{bug.name}: the text to replace is not (uniquely) in {relative}")
        path.write_text(text.replace(old, new))


def run(copy: Path, bug: Bug) -> list[str]:
    env = dict(os.environ, PYTHONPATH=str(copy), HOPPER_PLANNER_CONFIG=str(copy / "config"))
    result = subprocess.run([sys.executable, "-m", "pytest", "-q", "-rf", "--tb=no",
                             "-p", "no:cacheprovider", *bug.tests], cwd=copy, env=env,
                            capture_output=True, text=True, timeout=3600)
    check = subprocess.run([sys.executable, "-c", "import hopper_planner, sys; "
                            "print(hopper_planner.__file__)"], env=env, capture_output=True,
                           text=True, cwd=copy)
    if not check.stdout.startswith(str(copy)):
        raise SystemExit(f"the scratch copy is not the one imported: {check.stdout}")
    return re.findall(r"^FAILED (\S+)", result.stdout, flags=re.M)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="*", help="substrings of bug names to run")
    parser.add_argument("--json", type=Path, default=ROOT / "out" / "planted_bugs.json")
    args = parser.parse_args()
    results = {}
    survived = 0
    for bug in BUGS:
        if args.only and not any(s in bug.name for s in args.only):
            continue
        copy = scratch_copy()
        try:
            plant(copy, bug)
            failed = run(copy, bug)
        finally:
            shutil.rmtree(copy, ignore_errors=True)
        results[bug.name] = failed
        survived += not failed
        print(f"{'caught' if failed else 'SURVIVED'}: {bug.name} -- {len(failed)} failing tests")
        for name in failed:
            print(f"    {name}")
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(results, indent=1))
    return 1 if survived else 0


if __name__ == "__main__":
    sys.exit(main())
