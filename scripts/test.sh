#!/usr/bin/env bash
# The whole test suite: set up .venv (ROS 2 Kilted wheels) and run every test in it,
# then set up .venv-jazzy (ROS 2 Jazzy wheels) and run the ROS tests there too.
# .venv also gets Ray Tune (requirements-ray.txt): test/test_ray.py runs on its own after the
# suite (a two-node Ray cluster on loopback); GRIDNAV_TEST_RAY=0 leaves Ray out (test_ray.py then skips).
# Extra arguments go to pytest (one run of what they select, then the Jazzy step). The full run lists its
# 25 slowest tests (--durations=25): where the suite spends its time on a busy machine.
set -euo pipefail
cd "$(dirname "$0")/.."
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export MPLBACKEND=Agg
if [ "${GRIDNAV_TEST_RAY:-1}" = 1 ]; then
  venv="$(bash scripts/setup_env.sh kilted ray)"
else
  venv="$(bash scripts/setup_env.sh kilted)"
fi
echo "== tests on ROS 2 ${ROS_DISTRO:-kilted} ($venv)"
if [ $# -eq 0 ]; then
  "$venv/bin/python" -m pytest -q --durations=25 --ignore=test/test_ray.py
  echo "== Ray engine tests ($venv)"
  "$venv/bin/python" -m pytest -q test/test_ray.py
else
  "$venv/bin/python" -m pytest -q "$@"
fi
if [ -z "${ROS_DISTRO:-}" ] && [ -f requirements-ros-jazzy.txt ] && ls test/test_ros_*.py >/dev/null 2>&1; then
  venvj="$(bash scripts/setup_env.sh jazzy)"
  echo "== ROS tests on ROS 2 jazzy ($venvj)"
  "$venvj/bin/python" -m pytest -q test/test_ros_*.py "$@"
fi
