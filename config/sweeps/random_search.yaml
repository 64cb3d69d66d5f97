# A random search over Dyna-Q's settings on maze25: 16 draws (seeded by seed:), ranked by the final mean return.
# With Ray Tune and ASHA stopping the worst trials early:
#   gridnav sweep config/sweeps/random_search.yaml --engine ray --asha --grace-period 20
base:
  world: maze25
  algo: dyna_q
  episodes: 200
  planning_steps: 20
space:
  alpha: {loguniform: [0.05, 1.0]}
  gamma: {uniform: [0.8, 0.99]}
  epsilon_decay: {uniform: [0.8, 0.99]}
  planning: {choice: [vectorized, sequential]}
samples: 16
metric: mean_return
mode: max
seed: 0
