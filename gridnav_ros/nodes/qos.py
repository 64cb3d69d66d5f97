# Copyright 2026 gridnav_ros developers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""The QoS profiles of every gridnav topic, by name.

=====================  =========  ===============  =====  ==========================================
profile                reliable   durability       depth  topics
=====================  =========  ===============  =====  ==========================================
``LATCHED``            yes        transient local  1      /map, /goal_pose, /tf_static, trainer/run_dir
                                                            /policy_markers, /value_map, /greedy_path,
                                                            /trajectory
``COMMAND``            yes        volatile         100    /cmd_vel
``STATE``              yes        volatile         100    /odom, /tf, /scan, /bumper; agent_node's pose_topic
``STATE_BEST_EFFORT``  no         volatile         10     agent_node's pose_topic when its publishers
                                                            are best effort (some robot drivers)
``CLOCK``              yes        volatile         1      /clock (best-effort readers match too)
``POSE_INPUT``         yes        volatile         10     /initialpose
``RESULTS``            yes        transient local  1000   agent/episode_result (a late trainer gets them)
``STATS``              yes        transient local  1000   /episode_stats (a late echo sees the run)
=====================  =========  ===============  =====  ==========================================

Lock-step training needs every command and every odometry message delivered,
so nothing on the control loop is best-effort.  A reliable keep-last writer drops for a reader
what it holds no more: the control loop's writers keep 100 messages, so that a recorder starved
for a moment on a busy machine (lock-step runs at ~1000 steps/s) still gets every one.
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy


def _profile(depth: int, durability: DurabilityPolicy = DurabilityPolicy.VOLATILE) -> QoSProfile:
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE, durability=durability)


LATCHED = _profile(1, DurabilityPolicy.TRANSIENT_LOCAL)
COMMAND = _profile(100)
STATE = _profile(100)
STATE_BEST_EFFORT = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                               reliability=ReliabilityPolicy.BEST_EFFORT, durability=DurabilityPolicy.VOLATILE)
CLOCK = _profile(1)
POSE_INPUT = _profile(10)
RESULTS = _profile(1000, DurabilityPolicy.TRANSIENT_LOCAL)
STATS = _profile(1000, DurabilityPolicy.TRANSIENT_LOCAL)
