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


"""Many seeded runs at once: a local process pool (default) or Ray Tune; ``gridnav sweep``.

::

    from gridnav_ros.runmany import Task, run_tasks
    outcomes = run_tasks([Task("a", "mypkg.mod:fn", {"seed": 1}), ...], engine="local", workers=2)

Nothing here imports rclpy, and Ray is imported only when ``engine="ray"`` runs.
"""

from .engine import ENGINES, run_tasks
from .task import Interrupted, Outcome, Task, call, default_workers

__all__ = ["ENGINES", "Interrupted", "Outcome", "Task", "call", "default_workers", "run_tasks"]
