"""The ROS-free core of gridnav_ros: worlds, kinematics, rewards, agents, metrics."""
