#!/usr/bin/env bash
# Mutation run (mutmut) over the plain-Python core, with a fast test selection per group.
# Not part of CI: it takes tens of minutes. Each group runs in its own scratch copy of HEAD
# (the working tree is never touched) and writes a per-module score table.
#
#   bash tools/mutation.sh [group ...]      groups: numerics formulation (default: both)
#   MUTATION_DIR=/tmp/x MUTATION_SAMPLE=40 bash tools/mutation.sh numerics
#
# numerics:     integrators, quaternion (Cayley map), terrain, validation, ROS conversions,
#               against their unit tests and the terminal/schedule tests (rest checks, way section);
# formulation:  the constraint builders (hopper_planner/formulation/*), against the tests that
#               solve small tasks and recompute every residual independently (test/independent.py),
#               stopping at the first failure (-x).
# The core has about 6,000 mutants; every one against its tests takes hours on two cores. By
# default each source file contributes a fixed random sample (MUTATION_SAMPLE mutants per file,
# seed MUTATION_SEED), so the score is an estimate over a stated sample; MUTATION_SAMPLE=all
# runs every mutant.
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
    numerics) printf '%s\n' \
      'only_mutate=hopper_planner/integrators.py' \
      '    hopper_planner/quaternion.py' \
      '    hopper_planner/terrain/*' \
      '    hopper_planner/validation.py' \
      '    hopper_planner/ros/conversions.py' \
      'pytest_add_cli_args_test_selection=test/test_integrators.py' \
      '    test/test_quaternion.py' \
      '    test/test_terrain.py' \
      '    test/test_validation.py' \
      '    test/test_conversions.py' \
      '    test/test_terminal.py' \
      '    test/test_schedule.py' ;;
    formulation) printf '%s\n' \
      'only_mutate=hopper_planner/formulation/*' \
      'pytest_add_cli_args_test_selection=test/test_binding.py' \
      '    test/test_terminal.py' \
      '    test/test_planner.py' \
      'pytest_add_cli_args=-x' ;;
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
  start=$(date +%s)
  # generate the mutants only: a filter that matches nothing stops mutmut after generating
  (cd "$work" && "$mutmut" run "generate-only" >generate.log 2>&1) || true
  "$py" "$repo/tools/mutation_report.py" sample "$work" "${MUTATION_SAMPLE:-40}" \
    "${MUTATION_SEED:-1}" >"$work/sample.txt"
  echo "mutation[$group]: $(grep -c . "$work/sample.txt") mutants in $work (log: run.log)"
  (cd "$work" && xargs -a sample.txt "$mutmut" run --max-children "${MUTATION_JOBS:-2}" \
     >run.log 2>&1) || true
  (cd "$work" && "$mutmut" results --all true >results.txt 2>&1) || true
  "$py" "$repo/tools/mutation_report.py" report "$work" "$(( $(date +%s) - start ))"
done
