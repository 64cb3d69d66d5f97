"""Train over ROS 2: sim_node + agent_node + trainer_node with one parameters file.

    ros2 launch gridnav_ros train.launch.py
    ros2 launch gridnav_ros train.launch.py world:=grid4 episodes:=50 algorithm:=q_learning seed:=3
    ros2 launch gridnav_ros train.launch.py config:=/path/to/my.yaml run_dir:=runs/try1

Arguments left empty keep the value of the parameters file (default: the
package's ``config/train.yaml``); the shared ones (world, episodes, algorithm,
seed, robot, stepping) go to all three nodes.  When the trainer exits (its
episodes are done and the agent has saved its policy), the whole launch shuts
down.  ``gridnav_launch`` (``python -m gridnav_ros.launcher``) does the same
where the ``launch`` package is not installed.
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
SHARED_ARGS = (
    ("world", "built-in world or map file"),
    ("episodes", "episodes to train"),
    ("algorithm", "q_learning | sarsa | dyna_q | dqn | random"),
    ("seed", "seed of the world and the agent"),
    ("robot", "holonomic | ssmr"),
    ("stepping", "lockstep | realtime"),
)
INT_ARGS = ("episodes", "seed")


def _overrides(context):
    """The non-empty launch arguments as a parameter dict (typed)."""
    out = {}
    for name, _ in SHARED_ARGS:
        value = LaunchConfiguration(name).perform(context)
        if value != "":
            out[name] = int(value) if name in INT_ARGS else value
    return out


def _nodes(context, *args, **kwargs):
    config = LaunchConfiguration("config").perform(context)
    shared = _overrides(context)
    trainer = dict(shared)
    run_dir = LaunchConfiguration("run_dir").perform(context)
    if run_dir:
        trainer["run_dir"] = run_dir
    sim = Node(package=PACKAGE, executable="sim_node", name="sim_node", output="screen",
               parameters=[config, shared])
    agent = Node(package=PACKAGE, executable="agent_node", name="agent_node", output="screen",
                 parameters=[config, shared])
    trainer_node = Node(package=PACKAGE, executable="trainer_node", name="trainer_node",
                        output="screen", parameters=[config, trainer])
    stop_all = RegisterEventHandler(OnProcessExit(
        target_action=trainer_node,
        on_exit=[EmitEvent(event=Shutdown(reason="training finished"))]))
    return [sim, agent, trainer_node, stop_all]


def generate_launch_description():
    default_config = os.path.join(get_package_share_directory(PACKAGE), "config", "train.yaml")
    arguments = [DeclareLaunchArgument("config", default_value=default_config,
                                       description="ROS parameters file for the three nodes"),
                 DeclareLaunchArgument("run_dir", default_value="",
                                       description="run folder ('' : runs/<world>-<algo>-s<seed>-<time>)")]
    arguments += [DeclareLaunchArgument(name, default_value="", description=f"{text} ('': from the file)")
                  for name, text in SHARED_ARGS]
    return LaunchDescription(arguments + [OpaqueFunction(function=_nodes)])
