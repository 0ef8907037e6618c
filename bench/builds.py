"""Build time of every shipped task in a fresh process: cold (an empty disk cache), from the
serialised disk-cache entry, and from its native library once the cache's background worker
has compiled it. Not a test: prints a table, writes JSON.

    .venv/bin/python bench/builds.py [--json bench/builds.json] [--tasks obstacle gap ...]

Each row is three `hopper-plan TASK` processes on a disk cache of this run: the first builds
and writes the entry and starts the worker; the second runs while libraries are off
($HOPPER_PLANNER_CACHE_LIBRARIES=off: the serialised entry); the third after the worker is
done (the library). Build and solve are hopper-plan's own "build ... s (source)" numbers.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from hopper_planner.problem_cache import ENV, LIBRARIES_ENV, DiskCache

BIN = Path(sys.executable).parent
SHIPPED = ("obstacle", "gap", "somersault", "obstacle_rest", "gap_rest", "somersault_rest")
_SUMMARY = re.compile(r"solver succeeded: [^,]+, (\d+) iterations, build ([0-9.]+) s \((\w+)\), "
                      r"solve ([0-9.]+) s")
WORKER_LIMIT_S = 1800.0


def hopper_plan(task: str, cache: Path, libraries: bool) -> dict[str, Any]:
    env = dict(os.environ, **{ENV: str(cache), LIBRARIES_ENV: "on" if libraries else "off"})
    start = time.monotonic()
    done = subprocess.run([str(BIN / "hopper-plan"), task], env=env, capture_output=True,
                          text=True, check=False)
    wall = time.monotonic() - start
    found = _SUMMARY.search(done.stdout)
    if done.returncode != 0 or found is None:
        return {"ok": False, "wall_s": wall, "output": (done.stdout + done.stderr)[-500:]}
    return {"ok": True, "iterations": int(found.group(1)), "build_s": float(found.group(2)),
            "source": found.group(3), "solve_s": float(found.group(4)), "wall_s": wall}


def worker_seconds(cache: Path) -> float:
    """Wait for the background worker; how long that took."""
    disk, start = DiskCache(cache, 0), time.monotonic()
    while disk.pending_jobs() and time.monotonic() - start < WORKER_LIMIT_S:
        time.sleep(0.5)
    return time.monotonic() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path, default=Path(__file__).with_suffix(".json"))
    parser.add_argument("--tasks", nargs="+", default=list(SHIPPED))
    args = parser.parse_args()
    rows: dict[str, Any] = {}
    print(f"{'task':18s} {'built s':>8s} {'entry s':>8s} {'library s':>9s} {'compile wait s':>14s}"
          f"  {'iterations (cold/entry/library)':>31s}  {'solve s (cold/library)':>22s}")
    for task in args.tasks:
        cache = Path(tempfile.mkdtemp(prefix=f"hopper_builds_{task}_"))
        cold = hopper_plan(task, cache, libraries=True)
        entry = hopper_plan(task, cache, libraries=False)
        waited = worker_seconds(cache)
        library = hopper_plan(task, cache, libraries=True)
        failed = [p.read_text(errors="replace")[:300] for p in cache.glob("*.failed")]
        rows[task] = {"cold": cold, "entry": entry, "library": library,
                      "worker_wait_s": waited, "failed": failed}
        if not all(r["ok"] for r in (cold, entry, library)):
            print(f"{task:18s} failed: {[r.get('output', '') for r in (cold, entry, library)]}")
            continue
        print(f"{task:18s} {cold['build_s']:8.3f} {entry['build_s']:8.3f} "
              f"{library['build_s']:9.3f} {waited:14.1f}  "
              f"{cold['iterations']:>11d}/{entry['iterations']}/{library['iterations']} "
              f"({cold['source']}/{entry['source']}/{library['source']})"
              f"  {cold['solve_s']:11.3f}/{library['solve_s']:.3f}", flush=True)
    args.json.write_text(json.dumps(rows, indent=1))
    print(f"written {args.json}")


if __name__ == "__main__":
    main()
