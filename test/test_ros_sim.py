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

"""sim_node over real topics: /map, /goal_pose, /odom, /clock, TF, /reset_world, /cmd_vel, /initialpose."""

from __future__ import annotations

import math

import pytest

pytest.importorskip("rclpy")

from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped, Twist, TwistStamped  # noqa: E402
from nav_msgs.msg import OccupancyGrid, Odometry  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402

from gridnav_ros.core.worlds.grid import GridMap, parse_map, save_map_server  # noqa: E402
from gridnav_ros.nodes import qos  # noqa: E402
from gridnav_ros.nodes.compat import tf_message_type  # noqa: E402
from gridnav_ros.nodes.domain import lease_domain  # noqa: E402
from ros_harness import NodeProcess, Probe, node_env, write_params  # noqa: E402

# 3x4, asymmetric so a row flip or a transposition shows; walls at (0, 3) and (1, 1)
MAP = ["S..#", ".#..", "...G"]
RES, ORIGIN, PERIOD = 0.25, (1.0, -2.0), 0.5


def centre(row: int, col: int, rows: int = 3, res: float = RES, origin=ORIGIN):
    return origin[0] + (col + 0.5) * res, origin[1] + (rows - 1 - row + 0.5) * res


class Sim:
    """A running sim_node, a probe in its domain, and what the probe has received."""

    def __init__(self, tmp_path, params: dict, stamped: bool) -> None:
        self.lease = lease_domain()
        params = dict(params, enable_stamped_cmd_vel=stamped)
        pfile = write_params(tmp_path / f"sim_{self.lease.domain_id}.yaml", {"sim_node": params})
        self.proc = NodeProcess.node("sim_node", node_env(self.lease), pfile)
        self.probe = Probe(self.lease.domain_id)
        self.probe.watch.append(self.proc)
        self.maps = self.probe.subscribe(OccupancyGrid, "/map", qos.LATCHED)
        self.goals = self.probe.subscribe(PoseStamped, "/goal_pose", qos.LATCHED)
        self.odom = self.probe.subscribe(Odometry, "/odom", qos.STATE)
        self.clock = self.probe.subscribe(Clock, "/clock", qos.CLOCK)
        tf_type = tf_message_type()
        self.tf = self.probe.subscribe(tf_type, "/tf", qos.STATE) if tf_type else None
        self.tf_static = self.probe.subscribe(tf_type, "/tf_static", qos.LATCHED) if tf_type else None
        node = self.probe.node
        self.cmd = node.create_publisher(TwistStamped if stamped else Twist, "/cmd_vel", qos.COMMAND)
        self.initialpose = node.create_publisher(PoseWithCovarianceStamped, "/initialpose", qos.POSE_INPUT)
        self.stamped = stamped
        p = self.probe
        p.wait_for(lambda: self.maps and self.goals, "/map and /goal_pose")
        p.wait_for(lambda: self.cmd.get_subscription_count() > 0
                   and self.initialpose.get_subscription_count() > 0, "sim_node subscriptions")

    def reset(self):
        """Call /reset_world until it succeeds (it refuses while our /odom reader is unmatched)."""
        for _ in range(100):
            n = len(self.odom)
            res = self.probe.call(Trigger, "/reset_world")
            if res.success:
                self.probe.wait_for(lambda: len(self.odom) > n, "odometry after /reset_world")
                return res
            self.probe.wait_for(lambda: self.odom_matched(), "the sim's /odom publisher")
            self.probe.executor.spin_once(timeout_sec=0.05)
        raise AssertionError(f"/reset_world kept refusing: {res.message}")

    def odom_matched(self) -> bool:
        return self.probe.node.count_publishers("/odom") > 0

    def send(self, vx=0.0, vy=0.0, wz=0.0) -> None:
        msg = TwistStamped() if self.stamped else Twist()
        t = msg.twist if self.stamped else msg
        t.linear.x, t.linear.y, t.angular.z = float(vx), float(vy), float(wz)
        self.cmd.publish(msg)

    def step(self, vx=0.0, vy=0.0, wz=0.0) -> Odometry:
        n = len(self.odom)
        self.send(vx, vy, wz)
        self.probe.wait_for(lambda: len(self.odom) > n, f"odometry after cmd_vel ({vx}, {vy}, {wz})")
        return self.odom[-1]

    def close(self) -> int:
        rc = self.proc.stop()
        self.probe.close()
        self.lease.release()
        return rc


def stamp_s(msg) -> float:
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


@pytest.fixture(scope="module")
def sims(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("sim")
    grid = parse_map(MAP, name="asym")
    grid = GridMap(grid.cells, grid.start, grid.goal, resolution=RES, origin=ORIGIN, name="asym")
    save_map_server(grid, tmp / "asym.yaml")
    lock = Sim(tmp, {"world": str(tmp / "asym.yaml"), "seed": 0, "control_period": PERIOD}, stamped=False)
    rt = Sim(tmp, {"world": "grid4", "stepping": "realtime", "control_period": 0.1,
                   "cmd_vel_timeout": 0.25}, stamped=True)
    yield lock, rt
    codes = (lock.close(), rt.close())
    assert codes == (0, 0), (lock.proc.stderr[-2000:], rt.proc.stderr[-2000:])


def test_map_metadata_and_rows(sims):
    m = sims[0].maps[-1]
    assert m.header.frame_id == "map"
    assert (m.info.width, m.info.height) == (4, 3)
    assert m.info.resolution == pytest.approx(RES)
    assert (m.info.origin.position.x, m.info.origin.position.y) == pytest.approx(ORIGIN)
    assert m.info.origin.orientation.w == pytest.approx(1.0)
    # OccupancyGrid row 0 is the bottom row (grid row 2)
    assert list(m.data) == [0, 0, 0, 0,  0, 100, 0, 0,  0, 0, 0, 100]


def test_goal_pose(sims):
    g = sims[0].goals[-1]
    assert g.header.frame_id == "map"
    assert (g.pose.position.x, g.pose.position.y) == pytest.approx(centre(2, 3))


def test_reset_odom_frames_and_moves(sims):
    sim = sims[0]
    res = sim.reset()
    assert res.success and "cell (0, 0)" in res.message
    o = sim.odom[-1]
    assert (o.header.frame_id, o.child_frame_id) == ("odom", "base_link")
    assert (o.pose.pose.position.x, o.pose.pose.position.y) == pytest.approx(centre(0, 0))
    t0 = stamp_s(o)
    v = RES / PERIOD                     # one cell per control period
    o = sim.step(vx=v)                   # right
    assert (o.pose.pose.position.x, o.pose.pose.position.y) == pytest.approx(centre(0, 1))
    assert o.twist.twist.linear.x == pytest.approx(v)
    assert stamp_s(o) == pytest.approx(t0 + PERIOD)
    o = sim.step(vy=-v)                  # down into the wall at (1, 1): stays, zero velocity
    assert (o.pose.pose.position.x, o.pose.pose.position.y) == pytest.approx(centre(0, 1))
    assert o.twist.twist.linear.y == 0.0
    # a NaN command and a stop are not steps: the next move is one period later
    t1 = stamp_s(o)
    sim.send(vx=math.nan)
    sim.send()
    o = sim.step(vx=-v)                  # left
    assert (o.pose.pose.position.x, o.pose.pose.position.y) == pytest.approx(centre(0, 0))
    assert stamp_s(o) == pytest.approx(t1 + PERIOD)
    # /clock follows sim time (a move or two more if our /clock reader matched late)
    for k in range(20):
        o = sim.step(vx=v if k % 2 == 0 else -v)
        try:
            sim.probe.wait_for(lambda: sim.clock and stamp_s_clock(sim.clock[-1]) == pytest.approx(stamp_s(o)),
                               "/clock at the latest odometry stamp", timeout=2.0)
            break
        except AssertionError:
            if k == 19:
                raise


def stamp_s_clock(msg) -> float:
    return msg.clock.sec + msg.clock.nanosec * 1e-9


def test_initialpose_places_the_robot(sims):
    sim = sims[0]
    sim.reset()
    msg = PoseWithCovarianceStamped()
    msg.header.frame_id = "map"
    msg.pose.pose.position.x, msg.pose.pose.position.y = centre(2, 0)
    msg.pose.pose.orientation.w = 1.0
    sim.initialpose.publish(msg)
    # lock-step: placing publishes nothing; the next move starts from (2, 0).  /initialpose and
    # /cmd_vel are separate topics, so repeat the move until the placement has taken effect.
    for _ in range(50):
        o = sim.step(vx=RES / PERIOD)
        if (o.pose.pose.position.x, o.pose.pose.position.y) == pytest.approx(centre(2, 1)):
            break
    else:
        raise AssertionError("the robot never started from the /initialpose cell")


def test_tf(sims):
    if tf_message_type() is None:
        pytest.skip("tf2_msgs is not installed (the sim logs once and publishes no TF)")
    sim = sims[0]
    for k in range(20):         # /tf is volatile: repeat until our reader has matched
        sim.reset()
        try:
            sim.probe.wait_for(lambda: sim.tf and sim.tf_static, "/tf and /tf_static", timeout=2.0)
            break
        except AssertionError:
            if k == 19:
                raise
    t = sim.tf[-1].transforms[0]
    assert (t.header.frame_id, t.child_frame_id) == ("odom", "base_link")
    s = sim.tf_static[-1].transforms[0]
    assert (s.header.frame_id, s.child_frame_id) == ("map", "odom")


def test_realtime_held_command_then_timeout(sims):
    sim = sims[1]
    start = len(sim.odom)
    sim.probe.wait_for(lambda: len(sim.odom) >= start + 3, "periodic odometry without commands")
    sim.reset()
    x0 = sim.odom[-1].pose.pose.position.x
    assert x0 == pytest.approx(0.08)                         # grid4: 0.16 m cells
    sim.send(vx=1.6)                                         # one cell per 0.1 s, held 0.25 s
    sim.probe.wait_for(lambda: sim.odom[-1].pose.pose.position.x > x0 + 0.1, "the robot moving")
    # then the command expires: the robot stops and odometry keeps coming with zero velocity
    n = len(sim.odom)
    sim.probe.wait_for(lambda: len(sim.odom) > n + 5 and all(
        m.twist.twist.linear.x == 0.0 for m in sim.odom[-4:]), "the robot stopping")
    cols = round((sim.odom[-1].pose.pose.position.x - 0.08) / 0.16)
    assert 1 <= cols <= 3


def test_tf_code_path_with_a_stand_in_message(monkeypatch):
    """tf2_msgs has no PyPI wheel: exercise the TF publishing code in-process with a stand-in type."""
    import rclpy
    from rclpy.context import Context

    from gridnav_ros.nodes import compat, sim_node

    class FakeTF:
        def __init__(self, transforms):
            self.transforms = transforms

    class Recorder:
        def __init__(self):
            self.sent = []

        def publish(self, msg):
            self.sent.append([(t.header.frame_id, t.child_frame_id, t.transform.translation.x,
                               t.transform.translation.y) for t in msg.transforms])

    recorders = {}
    real = sim_node.SimNode.create_publisher

    def create_publisher(self, msg_type, topic, qos_profile, **kw):
        if msg_type is FakeTF:
            return recorders.setdefault(topic, Recorder())
        return real(self, msg_type, topic, qos_profile, **kw)

    monkeypatch.setattr(compat, "tf_message_type", lambda: FakeTF)
    monkeypatch.setattr(sim_node.SimNode, "create_publisher", create_publisher)
    with lease_domain() as lease:
        ctx = Context()
        rclpy.init(args=["--ros-args", "-p", "world:=grid4", "-p", "enable_stamped_cmd_vel:=false"],
                   context=ctx, domain_id=lease.domain_id)
        try:
            node = sim_node.SimNode(ctx)
            node._lockstep_move(node.world.action_names.index("right"))
            node.destroy_node()
        finally:
            ctx.try_shutdown()
    assert recorders["/tf_static"].sent == [[("map", "odom", 0.0, 0.0)]]
    (frame, child, x, y), = recorders["/tf"].sent[-1]
    assert (frame, child) == ("odom", "base_link") and (x, y) == pytest.approx((0.24, 0.56))
