#!/usr/bin/env bash
# Set up, then run the whole test suite (unit, planner, validation, ROS in-process,
# cross-process over DDS, colcon install layout).
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
export ROS_AUTOMATIC_DISCOVERY_RANGE=${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}
exec .venv/bin/python -m pytest -q test "$@"
