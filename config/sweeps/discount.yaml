# Seed 000's discount study as a sweep: Q-learning on the 20x20 grid, gamma from 0.1 to 0.99, three seeds each
# (600 episodes: gamma 0.8 and above converge, 0.5 needs about 1500 episodes, 0.1 never finds the shortest path).
#   gridnav sweep config/sweeps/discount.yaml --workers 2
base:
  world: grid20
  algo: q_learning
  episodes: 600
  alpha: 0.5
  epsilon: 0.1
  epsilon_schedule: constant
space:
  gamma: {grid: [0.1, 0.5, 0.8, 0.95, 0.99]}
  seed: {grid: [1, 2, 3]}
metric: convergence_episode
mode: min
