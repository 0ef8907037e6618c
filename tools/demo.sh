#!/usr/bin/env bash
# The main job: set up, then run planner node + simulator node + a scenario publisher in one
# process on the embedded default scenario (the paper's obstacle jump, sent as a height map).
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
export ROS_AUTOMATIC_DISCOVERY_RANGE=${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}
exec .venv/bin/hopper-demo "$@"
