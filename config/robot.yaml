# gridnav_ros on a real robot: agent_node drives a trained policy, trainer_node logs.
#
#   ros2 launch gridnav_ros robot.launch.py policy:=runs/maze25-dyna_q-s1-.../q_table.npz
#   ros2 run gridnav_ros agent_node --ros-args --params-file config/robot.yaml -p policy:=...
#
# The robot offers a pose (pose_topic, in the map frame -- see below), /map (its map
# server), /goal_pose, and takes /cmd_vel (Twist or TwistStamped: the agent publishes
# the type the base subscribes). Nothing here needs a simulator. Train the same grid
# headless first:
#
#   gridnav train --config config/robot.yaml --episodes 300
/**:
  ros__parameters:
    world: maps/maze25.yaml  # the map your map server serves: the agent checks /map against it
                             # (holes, reward, step limit come from it when the walls match)
    seed: 1
    episodes: 10             # episodes (goals) to drive before the trainer writes its summary
    algorithm: dyna_q
    robot: holonomic         # the thesis's grid moves, driven as turn-then-drive (execution below);
                             # ssmr: a skid-steer policy (heading in the state)
    heading_bins: 8
    control_period: 0.5      # seconds per cell / per heading bin: the nominal speeds
    stepping: realtime       # a robot moves by itself: no lock-step
    # the cells the agent learns on and the trainer scores (a start or goal given here is one of them):
    cell_size: 0.0           # agent cells in metres over /map (e.g. 0.25 over a 0.05 m SLAM map); 0: the map's
    robot_radius: 0.0        # inflate obstacles by the robot's radius (metres)
    unknown_blocked: true    # never drive into unknown (-1) cells

agent_node:
  ros__parameters:
    mode: eval               # train: learn on the robot (with reset_mode drive_to_start: unattended)
    policy: ""               # required in eval: the launch argument policy:=...
    reset_service: ""        # a robot has no /reset_world
    reset_mode: wait_for_goal  # or drive_to_start: drive back to the start cell after each episode
    execution: diff_drive    # linear.x and angular.z only: what nearly every base takes
    pose_topic: odom         # with TF (a real ROS 2 install) /odom is transformed map <- odom;
    pose_type: auto          # without TF give a map-frame pose: pose_topic:=amcl_pose
    map_frame: map
    max_linear_speed: 0.22   # the base's limits (TurtleBot3 Burger): moves slow down to these
    max_angular_speed: 2.84
    max_linear_accel: 0.0    # 0: no acceleration limit
    max_angular_accel: 0.0
    max_steps: 200
    stuck_after: 3           # the same move without progress 3 times: the episode ends as stuck
    odom_timeout: 0.5
    position_tolerance: 0.05
    heading_tolerance: 0.05

trainer_node:
  ros__parameters:
    out: runs
    idle_timeout: 0.0        # the robot waits for goals as long as it takes
    plot: true
