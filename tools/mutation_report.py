"""Helpers of tools/mutation.sh: draw the mutant sample, and tabulate mutmut's results.

    python tools/mutation_report.py sample WORK SIZE SEED   -> mutant names, one per line
    python tools/mutation_report.py report WORK SECONDS     -> WORK/summary.txt, survivors.txt
"""
from __future__ import annotations

import collections
import json
import pathlib
import random
import re
import subprocess
import sys


def sample(work: pathlib.Path, size: str, seed: int) -> list[str]:
    """Up to `size` mutants per source file (all when size is "all"), drawn reproducibly."""
    chosen: list[str] = []
    for meta in sorted((work / "mutants").rglob("*.py.meta")):
        names = sorted(json.loads(meta.read_text())["exit_code_by_key"])
        if size != "all" and len(names) > int(size):
            names = sorted(random.Random(f"{seed}:{meta.name}").sample(names, int(size)))
        chosen.extend(names)
    return chosen


def module_of(mutant: str) -> str:
    """hopper_planner.terrain.features.xǁRidgeǁheight__mutmut_3 -> hopper_planner.terrain.features"""
    return ".".join(p for p in mutant.split("__mutmut_")[0].split(".")
                    if not p.startswith(("x_", "xǁ")))


def report(work: pathlib.Path, seconds: int) -> str:
    sampled = set((work / "sample.txt").read_text().split())
    counts: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
    survivors = []
    for line in (work / "results.txt").read_text().splitlines():
        m = re.match(r"\s*(\S+__mutmut_\d+): (.+)$", line)
        if not m or m.group(1) not in sampled:
            continue
        counts[module_of(m.group(1))][m.group(2)] += 1
        if m.group(2) == "survived":
            survivors.append(m.group(1))
    head = f"{'module':40s} {'mutants':>7s} {'killed':>7s} {'survived':>9s} {'other':>6s}  score"
    rows, total = [head], collections.Counter()

    def row(name: str, c: collections.Counter) -> str:
        n, k, s = sum(c.values()), c["killed"] + c["timeout"], c["survived"]
        return f"{name:40s} {n:7d} {k:7d} {s:9d} {n - k - s:6d}  {k / max(1, k + s):5.1%}"

    for module, c in sorted(counts.items()):
        total.update(c)
        rows.append(row(module, c))
    rows.append(row("TOTAL", total))
    rows.append("score = killed / (killed + survived); other = not covered by the selected tests"
                f" ('no tests'), skipped or suspicious; {seconds} s")
    text = "\n".join(rows) + "\n"
    (work / "summary.txt").write_text(text)
    with open(work / "survivors.txt", "w", encoding="utf-8") as out:
        for name in survivors:
            diff = subprocess.run([str(work / ".venv" / "bin" / "mutmut"), "show", name],
                                  cwd=work, capture_output=True, text=True).stdout
            out.write(f"## {name}\n{diff}\n")
    return text


if __name__ == "__main__":
    command, where = sys.argv[1], pathlib.Path(sys.argv[2])
    if command == "sample":
        print("\n".join(sample(where, sys.argv[3], int(sys.argv[4]))))
    else:
        print(report(where, int(sys.argv[3])), end="")
