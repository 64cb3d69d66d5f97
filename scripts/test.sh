#!/usr/bin/env bash
# The whole test suite: set up .venv (ROS 2 Kilted wheels) and run every test in it,
# then set up .venv-jazzy (ROS 2 Jazzy wheels) and run the ROS tests there too.
# Extra arguments go to pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export MPLBACKEND=Agg
venv="$(bash scripts/setup_env.sh kilted)"
echo "== tests on ROS 2 ${ROS_DISTRO:-kilted} ($venv)"
"$venv/bin/python" -m pytest -q "$@"
if [ -z "${ROS_DISTRO:-}" ] && [ -f requirements-ros-jazzy.txt ] && ls test/test_ros_*.py >/dev/null 2>&1; then
  venvj="$(bash scripts/setup_env.sh jazzy)"
  echo "== ROS tests on ROS 2 jazzy ($venvj)"
  "$venvj/bin/python" -m pytest -q test/test_ros_*.py "$@"
fi
