"""gridnav_ros: reinforcement-learning grid navigation for ROS 2.

The package has two layers:

* :mod:`gridnav_ros.core` -- worlds, robot kinematics, rewards, agents and
  metrics in plain Python/numpy.  It never imports ``rclpy`` and trains
  headless at full speed (``gridnav train``).
* :mod:`gridnav_ros.nodes` -- thin ROS 2 node adapters over the core
  (``sim_node``, ``agent_node``, ``trainer_node``).
"""

__version__ = "0.1.0"
