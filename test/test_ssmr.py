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

"""Known-answer tests of the skid-steer kinematics and its discretisation (no ROS)."""

from __future__ import annotations

import math

import pytest

from gridnav_ros.core.robots.ssmr import (DriveArea, KinematicModel, SSMRAction, SSMRControl, SSMRParams,
                                          action_wheel_speeds, arc_step, bin_heading, body_velocity, cell_center,
                                          cell_move, default_control, heading_bin, integrate, pose_to_cell,
                                          side_velocities, step_pose, wheel_speeds, world_velocity, wrap_angle)

P = SSMRParams()
P0 = SSMRParams(x_icr=0.0)
A = DriveArea()
SPINS = (SSMRAction.SPIN_LEFT, SSMRAction.SPIN_RIGHT)
MOVES = (SSMRAction.FORWARD, SSMRAction.BACKWARD)


# ---------------------------------------------------------------- parameters

def test_defaults_are_the_thesis_robot():
    assert (P.r, P.c, P.a, P.b, P.x_icr) == (0.03, 0.065, 0.055, 0.055, 0.055)
    assert (A.width_m, A.height_m, A.rows, A.cols, A.heading_bins) == (4.0, 4.0, 25, 25, 8)


@pytest.mark.parametrize("kwargs, text", [
    ({"x_icr": 0.06}, "x_icr=0.06"),
    ({"x_icr": -0.056}, "x_icr=-0.056"),
    ({"r": 0.0}, "r=0.0"),
    ({"c": -0.1}, "c=-0.1"),
    ({"a": -0.01, "x_icr": 0.0}, "a=-0.01"),
    ({"b": float("nan")}, "b=nan"),
    ({"r": "big"}, "'big'"),
])
def test_invalid_params_raise_naming_the_value(kwargs, text):
    with pytest.raises(ValueError, match=text.replace(".", r"\.").replace("(", r"\(")):
        SSMRParams(**kwargs)


def test_x_icr_limits_are_inclusive():
    assert SSMRParams(x_icr=-0.055).x_icr == -0.055
    assert SSMRParams(x_icr=0.055).x_icr == 0.055


@pytest.mark.parametrize("kwargs, text", [
    ({"rows": 0}, "rows=0"),
    ({"cols": 2.5}, "cols"),
    ({"width_m": -4.0}, "width_m=-4.0"),
    ({"height_m": float("inf")}, "height_m=inf"),
    ({"heading_bins": 0}, "heading_bins=0"),
])
def test_invalid_drive_area_raises_naming_the_value(kwargs, text):
    with pytest.raises(ValueError, match=text):
        DriveArea(**kwargs)


@pytest.mark.parametrize("kwargs, text", [
    ({"period_s": 0.0, "wheel_speed_fwd": 1.0, "wheel_speed_spin": 1.0}, "period_s=0.0"),
    ({"period_s": 1.0, "wheel_speed_fwd": -1.0, "wheel_speed_spin": 1.0}, "wheel_speed_fwd=-1.0"),
    ({"period_s": 1.0, "wheel_speed_fwd": 1.0, "wheel_speed_spin": 0}, "wheel_speed_spin=0"),
])
def test_invalid_control_raises_naming_the_value(kwargs, text):
    with pytest.raises(ValueError, match=text):
        SSMRControl(**kwargs)


# ---------------------------------------------------------------- equations

def test_body_velocity_eq_2_11_and_2_12():
    vx, vy, omega = body_velocity(1.0, 3.0, P)
    assert vx == pytest.approx(0.03 * 4.0 / 2.0)
    assert omega == pytest.approx(0.03 * 2.0 / (2.0 * 0.065))
    assert vy == pytest.approx(-0.055 * omega)


def test_straight_line_has_no_slip():
    vx, vy, omega = body_velocity(2.0, 2.0, P)
    assert (vx, vy, omega) == (0.06, 0.0, 0.0)


@pytest.mark.parametrize("omega_l, omega_r", [(1.0, 3.0), (-2.0, 0.5), (4.0, -4.0), (0.0, 0.0)])
def test_wheel_speeds_inverts_body_velocity(omega_l, omega_r):
    vx, _, omega = body_velocity(omega_l, omega_r, P)
    assert wheel_speeds(vx, omega, P) == pytest.approx((omega_l, omega_r), abs=1e-12)


@pytest.mark.parametrize("vx, omega", [(0.1, 0.0), (0.0, 1.0), (-0.2, -0.7)])
def test_body_velocity_inverts_wheel_speeds(vx, omega):
    vx2, vy2, omega2 = body_velocity(*wheel_speeds(vx, omega, P), P)
    assert (vx2, omega2) == pytest.approx((vx, omega), abs=1e-12)
    assert vy2 == pytest.approx(-P.x_icr * omega, abs=1e-12)


def test_side_velocities_eq_2_10():
    omega_l, omega_r = 1.5, 2.5
    vx, _, omega = body_velocity(omega_l, omega_r, P)
    v_l, v_r, v_f, v_b = side_velocities(vx, omega, P)
    # the wheel pairs roll without longitudinal slip: V = r * wheel speed
    assert v_l == pytest.approx(P.r * omega_l)
    assert v_r == pytest.approx(P.r * omega_r)
    assert v_f == pytest.approx((P.b - P.x_icr) * omega)  # 0: the ICR is on the front axle
    assert v_b == pytest.approx((-P.x_icr - P.a) * omega)


def test_world_velocity_eq_2_13_matrix():
    omega_l, omega_r, theta = 1.2, -0.4, 0.7
    r, c, x_icr = P.r, P.c, P.x_icr
    jac = [[r / 2, r / 2], [x_icr * r / (2 * c), -x_icr * r / (2 * c)], [-r / (2 * c), r / (2 * c)]]
    body = [row[0] * omega_l + row[1] * omega_r for row in jac]
    expected = (math.cos(theta) * body[0] - math.sin(theta) * body[1],
                math.sin(theta) * body[0] + math.cos(theta) * body[1],
                body[2])
    assert world_velocity(omega_l, omega_r, theta, P) == pytest.approx(expected)


# ---------------------------------------------------------------- integration

@pytest.mark.parametrize("theta", [0.0, 0.5, math.pi / 2, -2.0, math.pi])
@pytest.mark.parametrize("speed", [2.0, -3.0])
def test_straight_line_matches_vx_t(theta, speed):
    t = 3.7
    vx = P.r * speed
    x, y, th = integrate((1.0, 2.0, theta), speed, speed, t, P)
    assert x == pytest.approx(1.0 + vx * t * math.cos(theta), abs=1e-15)
    assert y == pytest.approx(2.0 + vx * t * math.sin(theta), abs=1e-15)
    assert th == theta


def test_straight_line_along_x_is_exact():
    assert integrate((0.5, 1.0, 0.0), 2.0, 2.0, 2.0, P) == (0.5 + 0.03 * 2.0 * 2.0, 1.0, 0.0)


def test_spin_in_place_without_slip_keeps_the_centre_exactly():
    omega = P0.r * 2.0 / (2.0 * P0.c)
    for t in (0.1, 1.0, 3.3, 20.0):
        x, y, th = integrate((1.25, 2.5, 0.3), -1.0, 1.0, t, P0)
        assert (x, y) == (1.25, 2.5)
        assert th == pytest.approx(wrap_angle(0.3 + omega * t))


@pytest.mark.parametrize("omega_l", [1.0, -1.0])
@pytest.mark.parametrize("t", [0.4, 2.0, 7.5])
def test_spin_with_slip_follows_the_circle_about_the_icr(omega_l, t):
    x0, y0, th0 = 1.0, 2.0, 0.6
    omega = P.r * (-2.0 * omega_l) / (2.0 * P.c)
    x, y, th = integrate((x0, y0, th0), omega_l, -omega_l, t, P)
    th1 = th0 + omega * t
    assert th == pytest.approx(wrap_angle(th1))
    # the ICR is fixed at body (x_icr, 0); the centre is at body (-x_icr, 0) from it
    icr = (x0 + P.x_icr * math.cos(th0), y0 + P.x_icr * math.sin(th0))
    assert x == pytest.approx(icr[0] - P.x_icr * math.cos(th1), abs=1e-14)
    assert y == pytest.approx(icr[1] - P.x_icr * math.sin(th1), abs=1e-14)


def test_spin_half_turn_and_full_turn():
    omega = P.r * 2.0 / (2.0 * P.c)
    x, y, th = integrate((2.0, 2.0, 0.0), -1.0, 1.0, math.pi / omega, P)
    assert math.hypot(x - 2.0, y - 2.0) == pytest.approx(2 * P.x_icr)
    assert th == pytest.approx(math.pi)
    x, y, _ = integrate((2.0, 2.0, 0.0), -1.0, 1.0, 2 * math.pi / omega, P)
    assert (x, y) == pytest.approx((2.0, 2.0), abs=1e-14)


def test_arc_matches_fine_euler():
    pose = (0.3, 0.4, -1.0)
    omega_l, omega_r, t = 2.0, 5.0, 2.5
    n = 200_000
    x, y, th = pose
    for _ in range(n):
        xd, yd, thd = world_velocity(omega_l, omega_r, th, P)
        x, y, th = x + xd * t / n, y + yd * t / n, th + thd * t / n
    assert integrate(pose, omega_l, omega_r, t, P)[:2] == pytest.approx((x, y), abs=1e-5)


def test_substeps_only_change_round_off():
    one = integrate((0.3, 0.4, 3.0), 2.0, 5.0, 4.0, P)
    many = integrate((0.3, 0.4, 3.0), 2.0, 5.0, 4.0, P, substeps=97)
    assert many == pytest.approx(one, abs=1e-12)


def test_theta_is_wrapped():
    for t in (1.0, 5.0, 13.0, 40.0):
        th = integrate((0.0, 0.0, 3.0), -2.0, 2.0, t, P)[2]
        assert -math.pi < th <= math.pi
    assert wrap_angle(-math.pi) == math.pi
    assert wrap_angle(3 * math.pi) == pytest.approx(math.pi)


def test_arc_step_known_answers():
    assert arc_step((0.5, 1.0, 0.0), (0.16, 0.0, 0.0), 2.0) == (0.5 + 0.32, 1.0, 0.0)     # straight along x
    # a quarter circle of radius 1 about (0, 1), counter-clockwise from the origin: ends at (1, 1)
    x, y, th = arc_step((0.0, 0.0, 0.0), (math.pi / 2, 0.0, math.pi / 2), 1.0)
    assert (x, y, th) == pytest.approx((1.0, 1.0, math.pi / 2), abs=1e-15)
    # theta is not wrapped: a full turn ends at 2 pi, where it started
    assert arc_step((1.0, 2.0, 0.0), (1.0, 0.0, 2 * math.pi), 1.0) == pytest.approx((1.0, 2.0, 2 * math.pi))
    # integrate is body_velocity, then arc_step, then the wrap
    vel = body_velocity(2.0, 5.0, P)
    x, y, th = arc_step((0.3, 0.4, 3.0), vel, 4.0)
    assert integrate((0.3, 0.4, 3.0), 2.0, 5.0, 4.0, P) == (x, y, wrap_angle(th))


@pytest.mark.parametrize("kwargs, text", [
    ({"dt": -1.0}, "dt=-1.0"),
    ({"substeps": 0}, "substeps=0"),
    ({"pose": (0.0, float("nan"), 0.0)}, "y=nan"),
    ({"omega_l": float("inf")}, "omega_l=inf"),
])
def test_integrate_rejects_bad_input(kwargs, text):
    args = {"pose": (0.0, 0.0, 0.0), "omega_l": 1.0, "omega_r": 1.0, "dt": 1.0,
            "params": P} | kwargs
    with pytest.raises(ValueError, match=text):
        integrate(**args)


# ---------------------------------------------------------------- discretisation

def test_thesis_example_pose():
    assert pose_to_cell(2.5, 3.5, A) == (3, 15)
    assert heading_bin(math.radians(90), 8) == 2


@pytest.mark.parametrize("x, y, cell", [
    (0.0, 0.0, (24, 0)),          # lower-left corner: bottom row
    (4.0, 4.0, (0, 24)),          # far closed edges belong to the last cell
    (4.0, 0.0, (24, 24)),
    (0.0, 4.0, (0, 0)),
    (0.159, 0.159, (24, 0)),
    (0.161, 0.161, (23, 1)),
    (2.0, 2.0, (12, 12)),
])
def test_pose_to_cell_examples_and_edges(x, y, cell):
    assert pose_to_cell(x, y, A) == cell


def test_pose_to_cell_rejects_or_clips_outside_points():
    with pytest.raises(ValueError, match="outside"):
        pose_to_cell(-0.01, 1.0, A)
    with pytest.raises(ValueError, match="outside"):
        pose_to_cell(1.0, 4.01, A)
    with pytest.raises(ValueError, match="x=nan"):
        pose_to_cell(float("nan"), 1.0, A)
    assert pose_to_cell(-0.01, 4.01, A, clip=True) == (0, 0)
    assert pose_to_cell(9.0, -9.0, A, clip=True) == (24, 24)


def test_cell_center_round_trips_every_cell():
    area = DriveArea(width_m=3.0, height_m=2.0, rows=10, cols=15)
    for row in range(area.rows):
        for col in range(area.cols):
            assert pose_to_cell(*cell_center(row, col, area), area) == (row, col)
    assert cell_center(0, 0, A) == pytest.approx((0.08, 3.92))
    assert cell_center(24, 24, A) == pytest.approx((3.92, 0.08))
    with pytest.raises(ValueError, match="outside"):
        cell_center(25, 0, A)
    with pytest.raises(ValueError, match="outside"):
        cell_center(0, -1, A)


@pytest.mark.parametrize("degrees, expected", [
    (0, 0), (45, 1), (90, 2), (135, 3), (180, 4), (-180, 4), (-135, 5), (-90, 6), (-45, 7),
    (22.5, 1), (22.499, 0), (-22.5, 0), (-22.501, 7), (337.6, 0), (360 * 10 + 90, 2),
    (157.5, 4), (-157.5, 5), (-157.6, 4), (-157.4, 5),  # ties go CCW
])
def test_heading_bin_examples_and_edges(degrees, expected):
    assert heading_bin(math.radians(degrees), 8) == expected


@pytest.mark.parametrize("bins", [1, 2, 3, 4, 6, 8, 12, 16, 20])
def test_bin_heading_round_trips(bins):
    for b in range(bins):
        theta = bin_heading(b, bins)
        assert -math.pi < theta <= math.pi
        assert heading_bin(theta, bins) == b
        assert heading_bin(theta + 0.49 * 2 * math.pi / bins, bins) == b
        assert heading_bin(theta - 0.49 * 2 * math.pi / bins, bins) == b


def test_bin_heading_values_and_errors():
    assert bin_heading(0, 8) == 0.0
    assert bin_heading(2, 8) == pytest.approx(math.pi / 2)
    assert bin_heading(4, 8) == math.pi
    assert bin_heading(6, 8) == pytest.approx(-math.pi / 2)
    with pytest.raises(ValueError, match="8"):
        bin_heading(8, 8)
    with pytest.raises(ValueError, match="bins=0"):
        heading_bin(0.0, 0)


def test_drive_area_from_cells():
    area = DriveArea.from_cells(10, 20, cell_m=0.2)
    assert (area.width_m, area.height_m, area.rows, area.cols) == (4.0, 2.0, 10, 20)
    assert area.cell_w == pytest.approx(0.2) and area.cell_h == pytest.approx(0.2)
    assert area.contains(9, 19) and not area.contains(10, 0) and not area.contains(0, -1)


# ---------------------------------------------------------------- actions and control

def test_action_wheel_speeds_signs():
    control = SSMRControl(period_s=1.0, wheel_speed_fwd=2.0, wheel_speed_spin=1.5)
    assert action_wheel_speeds(SSMRAction.FORWARD, control) == (2.0, 2.0)
    assert action_wheel_speeds(SSMRAction.BACKWARD, control) == (-2.0, -2.0)
    assert action_wheel_speeds(SSMRAction.SPIN_LEFT, control) == (-1.5, 1.5)
    assert action_wheel_speeds(SSMRAction.SPIN_RIGHT, control) == (1.5, -1.5)
    assert action_wheel_speeds(3, control) == (1.5, -1.5)
    with pytest.raises(ValueError, match="action=4"):
        action_wheel_speeds(4, control)


def test_default_control_values():
    control = default_control(A, P)
    assert control.period_s == 1.0
    assert control.wheel_speed_fwd == pytest.approx(0.16 / 0.03)
    assert control.wheel_speed_spin == pytest.approx((math.pi / 4) * 0.065 / 0.03)
    assert control.wheel_speed_spin == pytest.approx(1.7, abs=0.002)  # the thesis's speed


@pytest.mark.parametrize("period_s", [0.25, 1.0, 3.0])
def test_default_control_moves_one_cell_and_one_bin(period_s):
    model = KinematicModel(A, P, default_control(A, P, period_s=period_s))
    for hbin, (d_row, d_col) in {0: (0, 1), 2: (-1, 0), 4: (0, -1), 6: (1, 0)}.items():
        start = model.state_to_pose(12, 12, hbin)
        x, y, th = model.step_pose(start, SSMRAction.FORWARD)
        assert (x, y) == pytest.approx(cell_center(12 + d_row, 12 + d_col, A), abs=1e-12)
        assert th == start[2]
        x, y, th = model.step_pose(start, SSMRAction.BACKWARD)
        assert (x, y) == pytest.approx(cell_center(12 - d_row, 12 - d_col, A), abs=1e-12)
    for hbin in range(8):
        start = model.state_to_pose(12, 12, hbin)
        left = model.step_pose(start, SSMRAction.SPIN_LEFT)[2]
        right = model.step_pose(start, SSMRAction.SPIN_RIGHT)[2]
        assert wrap_angle(left - start[2]) == pytest.approx(math.pi / 4, abs=1e-12)
        assert wrap_angle(right - start[2]) == pytest.approx(-math.pi / 4, abs=1e-12)


def test_spin_slip_of_the_default_control_is_a_quarter_cell():
    model = KinematicModel(A, P)
    x, y, _ = model.step_pose((2.0, 2.0, 0.0), SSMRAction.SPIN_LEFT)
    slip = math.hypot(x - 2.0, y - 2.0)
    assert slip == pytest.approx(2 * P.x_icr * math.sin(math.pi / 8))
    assert slip < A.cell_w / 2


# ---------------------------------------------------------------- the discrete model

@pytest.mark.parametrize("bins", [2, 3, 4, 6, 8, 12, 16])
@pytest.mark.parametrize("params", [P, P0, SSMRParams(x_icr=-0.055)])
def test_every_action_changes_the_discrete_state(bins, params):
    area = DriveArea(heading_bins=bins)
    model = KinematicModel(area, params, default_control(area, params))
    for hbin in range(bins):
        for row, col in ((12, 12), (0, 0), (24, 24), (3, 17)):
            for action in MOVES:
                row2, col2, hbin2 = model.step_discrete(row, col, hbin, action)
                assert (row2, col2) != (row, col) and hbin2 == hbin
                assert max(abs(row2 - row), abs(col2 - col)) == 1
            left = model.step_discrete(row, col, hbin, SSMRAction.SPIN_LEFT)
            right = model.step_discrete(row, col, hbin, SSMRAction.SPIN_RIGHT)
            assert left == (row, col, (hbin + 1) % bins)
            assert right == (row, col, (hbin - 1) % bins)


def test_discrete_moves_with_eight_bins():
    model = KinematicModel(A, P)
    fwd = {b: model.step_discrete(12, 12, b, SSMRAction.FORWARD)[:2] for b in range(8)}
    assert fwd == {0: (12, 13), 1: (11, 13), 2: (11, 12), 3: (11, 11),
                   4: (12, 11), 5: (13, 11), 6: (13, 12), 7: (13, 13)}
    for b in range(8):
        back = model.step_discrete(*model.step_discrete(12, 12, b, SSMRAction.FORWARD),
                                   SSMRAction.BACKWARD)
        assert back == (12, 12, b)


def test_discrete_step_matches_snapped_continuous_step():
    model = KinematicModel(A, P)
    for row in range(1, 24, 5):
        for col in range(1, 24, 4):
            for hbin in range(8):
                for action in SSMRAction:
                    pose = model.step_pose(model.state_to_pose(row, col, hbin), action)
                    expected = model.pose_to_state(pose)
                    assert model.step_discrete(row, col, hbin, action) == expected


def test_the_model_is_its_pure_functions():
    """step_pose and step_discrete are step_pose and cell_move with the model's robot, area and control."""
    model = KinematicModel(A, P)
    for hbin in range(8):
        for action in SSMRAction:
            pose = model.state_to_pose(7, 9, hbin)
            assert model.step_pose(pose, action) == step_pose(pose, action, P, model.control)
            d_row, d_col, d_bin = cell_move(hbin, action, A, P, model.control)
            assert model.step_discrete(7, 9, hbin, action) == (7 + d_row, 9 + d_col, (hbin + d_bin) % 8)
    assert cell_move(0, SSMRAction.FORWARD, A, P, model.control) == (0, 1, 0)       # east: one column right
    assert cell_move(2, int(SSMRAction.BACKWARD), A, P, model.control) == (1, 0, 0)  # facing north, back: down


def test_discrete_step_off_the_edge_leaves_the_drive_area():
    model = KinematicModel(A, P)
    row, col, _ = model.step_discrete(0, 24, 1, SSMRAction.FORWARD)
    assert (row, col) == (-1, 25) and not A.contains(row, col)


def test_discrete_step_rejects_bad_state():
    model = KinematicModel(A, P)
    with pytest.raises(ValueError, match="outside"):
        model.step_discrete(25, 0, 0, SSMRAction.FORWARD)
    with pytest.raises(ValueError, match="heading bin 8"):
        model.step_discrete(0, 0, 8, SSMRAction.FORWARD)
    with pytest.raises(ValueError, match="action=7"):
        model.step_discrete(0, 0, 0, 7)


def test_model_rejects_controls_that_do_not_move():
    slow = SSMRControl(period_s=1.0, wheel_speed_fwd=1.0, wheel_speed_spin=1.0)
    with pytest.raises(ValueError, match="FORWARD from heading bin 0"):
        KinematicModel(A, P, slow)   # 3 cm per step: never leaves a 16 cm cell
    with pytest.raises(ValueError, match="heading_bins=1"):
        KinematicModel(DriveArea(heading_bins=1), P)
    with pytest.raises(ValueError, match="BACKWARD"):
        KinematicModel(DriveArea(width_m=4.0, height_m=2.0), P)   # 2:1 cells, L = half a cell


def test_model_on_mildly_non_square_cells():
    area = DriveArea(width_m=4.0, height_m=3.0)
    model = KinematicModel(area, P)
    assert model.control.wheel_speed_fwd == pytest.approx(area.cell_h / P.r)
    assert model.step_discrete(5, 5, 0, SSMRAction.FORWARD) == (5, 6, 0)
    assert model.step_discrete(5, 5, 2, SSMRAction.FORWARD) == (4, 5, 2)
