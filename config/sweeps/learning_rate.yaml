# Seed 000's learning-rate study as a sweep: Q-learning on the 20x20 grid, alpha swept, three seeds each.
#   gridnav sweep config/sweeps/learning_rate.yaml --workers 2
base:
  world: grid20
  algo: q_learning
  episodes: 300
  epsilon: 0.1
  epsilon_schedule: constant
  gamma: 0.95
space:
  alpha: {grid: [0.05, 0.1, 0.3, 0.5, 0.8, 1.0]}
  seed: {grid: [1, 2, 3]}
metric: convergence_episode
mode: min
