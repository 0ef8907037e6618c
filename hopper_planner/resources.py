"""Where the shipped configuration lives, for a source checkout, a pip install and colcon.

Looked up in order: $HOPPER_PLANNER_CONFIG; ``config/`` beside the package in a source tree or
editable install; ``share/hopper_planner/config`` in any parent prefix of the installed module
(colcon install space) or in ``sys.prefix`` (pip / virtual environment).
"""
from __future__ import annotations

import copy
import functools
import os
import sys
from pathlib import Path
from typing import Any

import yaml

PACKAGE = "hopper_planner"
_SHARE = Path("share") / PACKAGE / "config"
_PARSED_KEPT = 32  # parsed files remembered (defaults, limits, a few task files)


def config_dir() -> Path:
    """The directory holding defaults.yaml, planner.yaml and tasks/."""
    override = os.environ.get("HOPPER_PLANNER_CONFIG")
    candidates = [Path(override)] if override else []
    here = Path(__file__).resolve().parent
    candidates.append(here.parent / "config")
    candidates.extend(parent / _SHARE for parent in here.parents)
    candidates.append(Path(sys.prefix) / _SHARE)
    for candidate in candidates:
        if (candidate / "defaults.yaml").is_file():
            return candidate
    raise FileNotFoundError(
        "hopper_planner configuration not found; looked in: " + ", ".join(map(str, candidates)))


def load_yaml(path: Path) -> Any:
    """Parse one YAML file (safe loader). A file parsed before and unchanged since (same
    modification time and size) is not parsed again: every goal a node plans merges the
    defaults, and parsing them took 50 ms. The caller gets its own copy to change."""
    info = os.stat(path)
    return copy.deepcopy(_parse(str(Path(path).resolve()), info.st_mtime_ns, info.st_size))


@functools.lru_cache(maxsize=_PARSED_KEPT)
def _parse(path: str, mtime_ns: int, size: int) -> Any:
    with open(path, "r", encoding="utf-8") as stream:
        return yaml.safe_load(stream)  # the pure loader: its errors quote the line


def defaults() -> dict[str, Any]:
    """The shipped defaults (config/defaults.yaml) as a fresh dictionary."""
    return load_yaml(config_dir() / "defaults.yaml")


def task_names() -> list[str]:
    """Names of the shipped task files in config/tasks/."""
    return sorted(p.stem for p in (config_dir() / "tasks").glob("*.yaml"))


def task_path(name_or_path: str) -> Path:
    """A shipped task name (``obstacle``) or a path to a task file, resolved to a path."""
    path = Path(name_or_path)
    if path.suffix in (".yaml", ".yml") or path.exists():
        return path
    return config_dir() / "tasks" / f"{name_or_path}.yaml"
