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

"""ament_python packaging: a colcon build installs executables to lib/gridnav_ros and
package.xml, the ament index marker, config/, launch/, maps/ and rviz/ to share/gridnav_ros.
"""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "gridnav_ros"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    # the C kernels of the core, compiled at first use (gridnav_ros/core/base/cbuild.py)
    package_data={f"{PACKAGE}.core.agents": ["*.c"], f"{PACKAGE}.core.arena": ["*.c"], f"{PACKAGE}.core.nav": ["*.c"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
        (f"share/{PACKAGE}/launch", glob("launch/*.launch.py")),
        (f"share/{PACKAGE}/maps", glob("maps/*")),
        (f"share/{PACKAGE}/rviz", glob("rviz/*.rviz")),
    ],
    install_requires=["setuptools", "numpy", "pyyaml", "gymnasium"],
    zip_safe=False,     # tabular_kernel.c is read from the installed package
    maintainer="gridnav_ros developers",
    maintainer_email="gridnav@example.org",
    description="Reinforcement-learning grid navigation for ROS 2 (sim, agent and trainer nodes).",
    license="Apache-2.0",
    # ray: gridnav sweep / gridnav experiment --engine ray (the pin of requirements-ray.txt)
    extras_require={"test": ["pytest"], "ray": ["ray[tune]==2.60.*"]},
    # gridnav_ros/entry.py: each imports its command inside a Ctrl-C guard
    entry_points={
        "console_scripts": [
            "gridnav = gridnav_ros.entry:gridnav",
            "gridnav_launch = gridnav_ros.entry:gridnav_launch",
            "sim_node = gridnav_ros.entry:sim_node",
            "agent_node = gridnav_ros.entry:agent_node",
            "trainer_node = gridnav_ros.entry:trainer_node",
            "recorder_node = gridnav_ros.entry:recorder_node",
        ],
    },
)
