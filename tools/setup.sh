#!/usr/bin/env bash
# Set up the virtual environment .venv at the repository root: ROS 2 Jazzy from PyPI wheels,
# CasADi (with IPOPT and MUMPS), numpy, scipy, and this package (editable), so that
# hopper-plan, hopper-demo, planner_node and simulator_node are in .venv/bin.
set -euo pipefail
cd "$(dirname "$0")/.."
python=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  "$python" -m venv .venv
fi
.venv/bin/python -m pip install --quiet --disable-pip-version-check --upgrade pip
.venv/bin/python -m pip install --quiet --disable-pip-version-check -r requirements-test.txt
.venv/bin/python -m pip install --quiet --disable-pip-version-check --no-deps -e .
echo "setup: .venv ready ($(.venv/bin/python -c 'import casadi, rclpy; print("casadi", casadi.__version__)'))"
