"""The QoS profiles of every gridnav topic, by name.

=====================  =========  ===============  =====  ==========================================
profile                reliable   durability       depth  topics
=====================  =========  ===============  =====  ==========================================
``LATCHED``            yes        transient local  1      /map, /goal_pose, /tf_static, trainer/run_dir
``COMMAND``            yes        volatile         10     /cmd_vel
``STATE``              yes        volatile         10     /odom, /tf
``CLOCK``              yes        volatile         1      /clock (best-effort readers match too)
``POSE_INPUT``         yes        volatile         10     /initialpose
``RESULTS``            yes        transient local  1000   agent/episode_result (a late trainer gets them)
``STATS``              yes        transient local  1000   /episode_stats (a late echo sees the run)
=====================  =========  ===============  =====  ==========================================

Lock-step training needs every command and every odometry message delivered,
so nothing on the control loop is best-effort.
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy


def _profile(depth: int, durability: DurabilityPolicy = DurabilityPolicy.VOLATILE) -> QoSProfile:
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE, durability=durability)


LATCHED = _profile(1, DurabilityPolicy.TRANSIENT_LOCAL)
COMMAND = _profile(10)
STATE = _profile(10)
CLOCK = _profile(1)
POSE_INPUT = _profile(10)
RESULTS = _profile(1000, DurabilityPolicy.TRANSIENT_LOCAL)
STATS = _profile(1000, DurabilityPolicy.TRANSIENT_LOCAL)
