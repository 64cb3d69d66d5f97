# gridnav_ros: seed 004's moving-obstacle arena over ROS 2 (ROS 2 parameters file).
#
#   ros2 run gridnav_ros sim_node --ros-args --params-file config/arena.yaml
#   ros2 run gridnav_ros agent_node --ros-args --params-file config/arena.yaml
#   ros2 run gridnav_ros trainer_node --ros-args --params-file config/arena.yaml
#   gridnav_launch --config config/arena.yaml             # from a venv
#
# The arena settings live under /** so that the three nodes agree on world, seed, obs
# and the arena's geometry (the agent rebuilds the core's observation from /scan and
# /odom with them).  arena_* values equal to the arena's defaults leave the world's own
# (arena_random: random start and phase, +-20 % obstacle speeds).  A lock-step run
# repeats `gridnav train --world arena --obs scan --algo dqn --envs 1` with the same seed.
/**:
  ros__parameters:
    world: arena             # arena | arena_random
    seed: 1
    episodes: 200
    algorithm: dqn
    stepping: lockstep       # lockstep (one /cmd_vel = one step) | realtime (sim only: 60 Hz frames)
    obs: scan                # scan (/scan + /odom) | pixels (/camera/image_raw)
    arena_scale: 0.01        # metres per arena pixel: 400 px = 4 m
    arena_radius: 5.0        # px, robot and obstacles
    arena_agent_speed: 120.0 # px/s
    arena_max_frames: 3600   # 60 s at 60 frames/s
    arena_frame_skip: 3
    arena_beams: 32
    arena_max_range: 200.0   # px (2.0 m)
    arena_stack: 2
    arena_image_size: 160

sim_node:
  ros__parameters:
    publish_image: false     # /camera/image_raw (always with obs: pixels)
    cmd_vel_timeout: 0.5     # realtime: a command older than this (s) is a stay

agent_node:
  ros__parameters:
    dqn_options: ""          # e.g. "{hidden: [64], warmup: 500}"
    policy_out: ""           # "": the trainer's run folder (policy.pt)

trainer_node:
  ros__parameters:
    window: 100
    out: runs
    run_dir: ""
    plot: true
