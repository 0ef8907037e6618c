"""The background worker of the disk cache: ``python -m hopper_planner.cache_worker JOB``.

Started by :meth:`hopper_planner.problem_cache.DiskCache.request` after a plan, in its own
process and session — nothing it does shares a thread or the GIL with a planner, and it
outlives a short process (hopper-plan) that asked. It writes the job's entry unless one is on
disk (building the problem from the job's task: planner_node writes none itself), then
compiles the entry's native library. Workers run one at a time per cache directory (a lock
file), at the configured niceness. A failure is noted in ``<digest>.failed``; the job file is
removed whatever happens.
"""
from __future__ import annotations

import fcntl
import os
import pickle
import sys
import traceback
from pathlib import Path

from hopper_planner.formulation.assembly import Formulation
from hopper_planner.problem_cache import DiskCache, Job

LOCK = "worker.lock"


def run(job_path: Path) -> int:
    """Do the job in `job_path`; 0 on success, 1 when it failed (noted beside the entry)."""
    try:
        job: Job = pickle.loads(job_path.read_bytes())
    except Exception as error:  # noqa: BLE001 - noted under the job's own name (its digest)
        _note(job_path.with_suffix(".failed"), f"the job did not unpickle: {error!r}")
        job_path.unlink(missing_ok=True)
        return 1
    cache = DiskCache(Path(job.directory), job.max_bytes, job.compiler, job.nice)
    try:
        os.nice(job.nice)
        with open(cache.directory / LOCK, "a") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)  # one worker at a time: a 2-core robot still plans
            found = cache.load(job.structure, libraries=False)
            if found.snapshot is not None:
                form = Formulation.restore(job.task, found.snapshot)
            else:
                form = Formulation(job.task)
                warning = cache.store(job.structure, form.snapshot())
                if warning:
                    raise OSError(warning)
            if job.compiler is not None:
                cache.store_library(job.structure, form)
        return 0
    except Exception as error:  # noqa: BLE001 - any failure is noted, never retried blindly
        cache.record_failure(job.structure, f"{type(error).__name__}: {error}\n"
                             + traceback.format_exc(limit=3))
        return 1
    finally:
        job_path.unlink(missing_ok=True)


def _note(path: Path, reason: str) -> None:
    try:
        path.write_text(reason)
    except OSError:
        pass


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1:
        print("usage: python -m hopper_planner.cache_worker JOB", file=sys.stderr)
        return 2
    return run(Path(argv[0]))


if __name__ == "__main__":
    sys.exit(main())
