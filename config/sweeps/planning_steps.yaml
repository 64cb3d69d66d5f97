# Seed 003's planning-steps study as a sweep: Dyna-Q on maze25 with the thesis's settings (the defaults, but
# for the Q-table's start: the thesis's at 0, not Dyna-Q's optimistic default), n = 0, 5, 50, 100 planning
# steps, three seeds each.
#   gridnav sweep config/sweeps/planning_steps.yaml --workers 2
base:
  world: maze25
  algo: dyna_q
  episodes: 200
  q_init: 0.0
space:
  planning_steps: {grid: [0, 5, 50, 100]}
  seed: {grid: [1, 2, 3]}
metric: convergence_episode
mode: min
