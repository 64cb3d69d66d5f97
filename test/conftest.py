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

"""Shared test set-up: DDS traffic stays on loopback, each pytest run gets its own domain.

The domain is leased (:func:`gridnav_ros.nodes.domain.lease_domain`) and held while pytest runs, so
no other run is given it; a ``gridnav_launch`` a test starts without ``--domain-id`` uses it (the
lease is its ancestor's), and tests that need a domain of their own lease one.

No node process outlives its test: one left running (a test that failed before
stopping it) would hold a domain the next test leases, and talk to it.
"""

import os
import signal
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
if not os.environ.get("ROS_DOMAIN_ID", "").strip():
    from gridnav_ros.nodes.domain import lease_domain

    _DOMAIN = lease_domain()            # held until pytest exits
    os.environ["ROS_DOMAIN_ID"] = str(_DOMAIN.domain_id)
os.environ.setdefault("MPLBACKEND", "Agg")
if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
    # A suite started as a background job (`cmd &` in a script) gets SIGINT ignored, and every process it
    # starts would inherit that (Python then installs no Ctrl-C handler): the tests that send SIGINT, as a
    # terminal's Ctrl-C does, need the terminal's disposition.  A handler is reset to the default at exec.
    signal.signal(signal.SIGINT, signal.default_int_handler)


def pytest_collection_modifyitems(items):
    """``ros`` marks every test of the ``test_ros_*.py`` files (``-m "not ros"``: the core alone)."""
    for item in items:
        if item.path.name.startswith("test_ros_"):
            item.add_marker(pytest.mark.ros)


@pytest.fixture(autouse=True)
def _no_node_outlives_its_test():
    """Kill the node processes a test started and left running (module fixtures' own are theirs)."""
    harness = sys.modules.get("ros_harness")
    before = set(map(id, harness.NodeProcess.live)) if harness else set()
    yield
    harness = sys.modules.get("ros_harness")
    if harness is None:
        return
    for proc in [p for p in harness.NodeProcess.live if id(p) not in before]:
        if proc.running():
            proc.proc.kill()
            proc.proc.wait(10)
        harness.NodeProcess.live.remove(proc)
