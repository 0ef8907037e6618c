#!/usr/bin/env bash
# Mutation run (mutmut) over the plain-Python core, with a fast test selection per group.
# Not part of CI: it takes minutes to an hour. Each group runs in its own scratch copy of HEAD
# (the working tree is never touched) and writes a per-module score table.
#
#   bash tools/mutation.sh [group ...]      groups: numerics formulation (default: both)
#   MUTATION_DIR=/tmp/x bash tools/mutation.sh numerics
#
# numerics:     integrators, quaternion (Cayley map), terrain, validation, ROS conversions,
#               against their unit tests;
# formulation:  the constraint builders (hopper_planner/formulation/*), against the tests that
#               solve small tasks and recompute every residual independently (test/independent.py).
# Results: $MUTATION_DIR/<group>/summary.txt (score per module) and survivors.txt (each survivor's
# diff); `cd $MUTATION_DIR/<group> && .venv/bin/mutmut browse` to inspect interactively.
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
py="$repo/.venv/bin/python"
[ -x "$py" ] || bash "$repo/tools/setup.sh"
"$py" -c "import mutmut" 2>/dev/null || "$py" -m pip install -q "mutmut==3.8.1"
mutmut="$repo/.venv/bin/mutmut"
root=${MUTATION_DIR:-${TMPDIR:-/tmp}/hopper_mutation}
groups=("$@")
[ ${#groups[@]} -gt 0 ] || groups=(numerics formulation)

config_for() {
  case "$1" in
    numerics) cat <<'EOF'
only_mutate=hopper_planner/integrators.py
    hopper_planner/quaternion.py
    hopper_planner/terrain/*
    hopper_planner/validation.py
    hopper_planner/ros/conversions.py
pytest_add_cli_args_test_selection=test/test_integrators.py
    test/test_quaternion.py
    test/test_terrain.py
    test/test_validation.py
    test/test_conversions.py
EOF
    ;;
    formulation) cat <<'EOF'
only_mutate=hopper_planner/formulation/*
pytest_add_cli_args_test_selection=test/test_binding.py
    test/test_terminal.py
    test/test_planner.py
pytest_add_cli_args=-x
EOF
    ;;
    *) echo "unknown group: $1 (numerics, formulation)" >&2; exit 2 ;;
  esac
}

for group in "${groups[@]}"; do
  work="$root/$group"
  rm -rf "$work"; mkdir -p "$work"
  git -C "$repo" archive HEAD | tar -x -C "$work"
  { printf '\n[mutmut]\nsource_paths=hopper_planner/\nalso_copy=config/\n    pytest.ini\n'
    config_for "$group"; } >>"$work/setup.cfg"
  ln -s "$repo/.venv" "$work/.venv"
  echo "mutation[$group]: running in $work (log: $work/run.log)"
  start=$(date +%s)
  (cd "$work" && "$mutmut" run --max-children "${MUTATION_JOBS:-2}" >run.log 2>&1) || true
  (cd "$work" && "$mutmut" results --all true >results.txt 2>&1) || true
  "$py" - "$work" "$(( $(date +%s) - start ))" <<'EOF'
import collections, pathlib, re, subprocess, sys
work, seconds = pathlib.Path(sys.argv[1]), int(sys.argv[2])
counts = collections.defaultdict(collections.Counter)
survivors = []
for line in (work / "results.txt").read_text().splitlines():
    m = re.match(r"\s*(\S+)__mutmut_\d+: (.+)$", line)
    if not m:
        continue
    module = ".".join(p for p in m.group(1).split(".") if not p.startswith(("x_", "xǁ")))
    counts[module][m.group(2)] += 1
    if m.group(2) == "survived":
        survivors.append(line.split(":")[0].strip())
rows = ["module                                   mutants  killed  survived  other  score"]
total = collections.Counter()
for module, c in sorted(counts.items()):
    n = sum(c.values()); k = c["killed"] + c["timeout"]; s = c["survived"]
    total.update(c)
    rows.append(f"{module:40s} {n:7d} {k:7d} {s:9d} {n - k - s:6d}  {k / max(1, k + s):5.1%}")
n = sum(total.values()); k = total["killed"] + total["timeout"]; s = total["survived"]
rows.append(f"{'TOTAL':40s} {n:7d} {k:7d} {s:9d} {n - k - s:6d}  {k / max(1, k + s):5.1%}")
rows.append(f"(score = killed / (killed + survived); 'other' = no tests, skipped, suspicious;"
            f" {seconds} s)")
(work / "summary.txt").write_text("\n".join(rows) + "\n")
print("\n".join(rows))
with open(work / "survivors.txt", "w") as out:
    for name in survivors:
        diff = subprocess.run([str(work / ".venv/bin/mutmut"), "show", name], cwd=work,
                              capture_output=True, text=True).stdout
        out.write(f"## {name}\n{diff}\n")
EOF
done
