# gridnav_ros on a real robot: agent_node follows a trained policy, trainer_node logs.
#
#   ros2 launch gridnav_ros robot.launch.py policy:=runs/maze25-dyna_q-s1-.../q_table.npz
#
# The robot provides /odom (read as a map-frame pose), /map and takes /cmd_vel; every
# /goal_pose message starts one episode from wherever the robot stands.
/**:
  ros__parameters:
    world: ""                # learn the model from /map alone (no sim on a robot)
    seed: 1
    episodes: 10             # goals to drive to before the trainer writes its summary
    algorithm: dyna_q
    robot: ssmr              # a differential-drive / skid-steer base
    heading_bins: 8
    control_period: 0.5      # seconds per cell / per heading bin: sets the speeds
    stepping: realtime

agent_node:
  ros__parameters:
    mode: eval
    policy: ""               # required: the launch argument policy:=...
    reset_service: ""        # a robot has no /reset_world
    max_steps: 200
    odom_timeout: 0.5
    position_tolerance: 0.05
    heading_tolerance: 0.05

trainer_node:
  ros__parameters:
    out: runs
    idle_timeout: 0.0        # the robot waits for goals as long as it takes
    plot: true
