"""ROS 2 nodes over the core: ``sim_node``, ``agent_node`` and ``trainer_node``.

The node modules import rclpy; :mod:`.params`, :mod:`.robots`, :mod:`.worlds`,
:mod:`.episode`, :mod:`.distro` and :mod:`.domain` do not, so the launcher and
the tests can use them anywhere.  The interfaces are documented in
``docs/ros.md``.
"""
