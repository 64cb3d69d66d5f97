"""Drive a real robot with a trained policy: agent_node (eval, realtime) + trainer_node (logging).

    ros2 launch gridnav_ros robot.launch.py policy:=/path/to/q_table.npz
    ros2 launch gridnav_ros robot.launch.py policy:=q.npz config:=my_robot.yaml episodes:=3

The robot (or its drivers) must provide /odom, /map and take /cmd_vel; send goals on
/goal_pose (e.g. RViz's "2D Goal Pose").  The launch ends when the trainer has logged
``episodes`` goals.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, OpaqueFunction, RegisterEventHandler
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

PACKAGE = "gridnav_ros"


def _nodes(context, *args, **kwargs):
    config = LaunchConfiguration("config").perform(context)
    agent_overrides = {"policy": LaunchConfiguration("policy").perform(context)}
    shared = {}
    episodes = LaunchConfiguration("episodes").perform(context)
    if episodes:
        shared["episodes"] = int(episodes)
    agent = Node(package=PACKAGE, executable="agent_node", name="agent_node", output="screen",
                 parameters=[config, shared, agent_overrides])
    trainer = Node(package=PACKAGE, executable="trainer_node", name="trainer_node", output="screen",
                   parameters=[config, shared])
    stop_all = RegisterEventHandler(OnProcessExit(
        target_action=trainer, on_exit=[EmitEvent(event=Shutdown(reason="all goals logged"))]))
    return [agent, trainer, stop_all]


def generate_launch_description():
    default_config = os.path.join(get_package_share_directory(PACKAGE), "config", "robot.yaml")
    return LaunchDescription([
        DeclareLaunchArgument("config", default_value=default_config,
                              description="ROS parameters file for agent_node and trainer_node"),
        DeclareLaunchArgument("policy", description="the trained policy file (.npz / .pt)"),
        DeclareLaunchArgument("episodes", default_value="", description="goals to log ('': from the file)"),
        OpaqueFunction(function=_nodes),
    ])
