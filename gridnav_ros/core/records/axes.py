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

"""Axis conventions of every plot: whole-number ticks on a count axis, plain numbers on a log axis.

matplotlib is imported by these functions only (they are called while a figure is drawn).
"""

from __future__ import annotations


def integer_ticks(axis) -> None:
    """Ticks at whole numbers only on ``axis`` (episodes, steps: never 2.5)."""
    from matplotlib.ticker import MaxNLocator

    axis.set_major_locator(MaxNLocator(integer=True))


def plain_log_axis(axis) -> None:
    """Label a log-scaled ``axis`` with plain numbers (``400``, ``0.002``), not ``4x10^2``, on its major
    ticks and, where the axis spans few decades, on the minor ticks matplotlib chooses to label.
    """
    from matplotlib.ticker import LogFormatter

    axis.set_major_formatter(LogFormatter())
    axis.set_minor_formatter(LogFormatter(labelOnlyBase=False, minor_thresholds=(2, 0.5)))
