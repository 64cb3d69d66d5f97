# gridnav_ros: the default training run (ROS 2 parameters file).
#
#   ros2 launch gridnav_ros train.launch.py              # installed with colcon
#   gridnav_launch --config config/train.yaml            # from a venv (python -m gridnav_ros.launcher)
#   ros2 run gridnav_ros sim_node --ros-args --params-file config/train.yaml
#
# Settings under /** reach every node (each reads the ones it declares), so the
# simulator, the agent and the trainer always agree on the world, seed, robot
# and timing.  Every parameter, its default and its range: docs/ros.md.
# enable_stamped_cmd_vel is left out on purpose: it defaults to the running
# distribution's convention (TwistStamped from Kilted on, Twist on Jazzy); set
# it here, under /**, to force one.
/**:
  ros__parameters:
    world: maze25            # built-in world (gridnav worlds) or a map file (ASCII / map_server YAML)
    seed: 1
    episodes: 200
    algorithm: dyna_q        # q_learning | sarsa | dyna_q | dqn | random | reinforce | actor_critic | a2c | ppo
    robot: holonomic         # holonomic | ssmr (skid-steer, heading bins)
    heading_bins: 8
    control_period: 1.0      # seconds per action (sim time in lockstep)
    stepping: lockstep       # lockstep | realtime

sim_node:
  ros__parameters:
    random_start: false
    cmd_vel_timeout: 0.5     # realtime: stop on a command older than this (s)
    map_frame: map
    odom_frame: odom
    base_frame: base_link
    publish_tf: true         # /tf, /tf_static where tf2_msgs is installed
    publish_clock: true

agent_node:
  ros__parameters:
    mode: train              # train | eval (eval needs policy)
    use_world: true          # holes/cliffs/noise/reward from `world` when its walls match /map
    max_steps: 0             # 0: the world's own (maze25: 500)
    reward: ""               # "": the world's own
    # alpha, gamma, the epsilon settings and q_init are left unset: each algorithm's own applies (tabular
    # alpha 0.8, gamma 0.9, epsilon 0.7 -> 0.01 by x0.9, the thesis's; SARSA alpha 0.3 and epsilon down to 0;
    # Dyna-Q's and SARSA's Q-tables start optimistic, at the largest return the world allows; DQN and PG
    # their preset's: docs/tabular.md).  A value set here applies to every algorithm, e.g. gamma: 0.95
    planning_steps: 100
    planning: vectorized     # Dyna-Q planning order: vectorized (one batch) or sequential (the textbook loop)
    dqn_options: ""          # DQN only, a YAML mapping, e.g. "{double: true}"
    pg_options: ""           # reinforce | actor_critic | a2c | ppo only, e.g. "{preset: grid}"
    policy: ""               # start from this policy file
    policy_out: ""           # "": the trainer's run folder
    save_every: 0
    odom_timeout: 1.0
    reset_service: reset_world
    reset_wait: 5.0

trainer_node:
  ros__parameters:
    window: 100
    out: runs
    run_dir: ""              # "": runs/<world>-<algorithm>-s<seed>-<UTC time>
    plot: true
    print_stats: true
    idle_timeout: 300.0      # no result for 5 min: a node has stopped; say which, exit 1
    finish_timeout: 10.0
