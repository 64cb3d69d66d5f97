#!/usr/bin/env bash
# The main job: set up .venv, then train Dyna-Q(100) on the built-in 25x25 maze,
# streaming per-episode stats and printing the results table.
# Extra arguments go to the trainer, e.g. `scripts/run.sh --episodes 200 --seed 3`.
set -euo pipefail
cd "$(dirname "$0")/.."
venv="$(bash scripts/setup_env.sh kilted)"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
exec "$venv/bin/gridnav_launch" --config config/train.yaml "$@"
