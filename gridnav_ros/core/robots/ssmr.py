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

"""Kinematics of a four-wheeled skid-steer mobile robot (SSMR) on a grid.

The robot model of the *kinematic* grid world: the continuous skid-steer model
of seed 003's thesis (section 2.2.2, eqs. 2.10-2.13, after Kozłowski & Pazderski,
"Modeling and control of a 4-wheel skid-steering mobile robot", 2004), integrated
exactly over a control period (the circular arc of the velocity motion model,
Thrun, Burgard & Fox, *Probabilistic Robotics*, 2005, section 5.3), and the rules
that snap its poses to discrete grid states ``(row, col, heading_bin)`` on a
:class:`DriveArea`.  Units and frames follow REP-103: metres, seconds, radians;
``x`` east, ``y`` north, ``theta`` counter-clockwise from ``+x``, wrapped to
``(-pi, pi]``.  Pure Python (``math`` only), no global state, never ``rclpy``.

The derivation, its worked numbers and the references are in docs/ssmr.md.  Each
step is a pure function:

* :func:`body_velocity` -- wheel speeds -> body velocity ``(v_x, v_y, omega)`` (eqs. 2.11, 2.12)
* :func:`side_velocities` -- the wheel pairs' and axles' speeds (eq. 2.10)
* :func:`world_velocity` -- wheel speeds at a heading -> world velocity (eq. 2.13)
* :func:`arc_step` -- pose, body velocity, step time -> pose (the exact solution of eq. 2.13)
* :func:`integrate` -- pose, wheel speeds, step time -> pose
* :func:`step_pose` -- pose, action -> the pose one control period later
* :func:`cell_move` -- an action's discrete move from a heading bin (the snapped :func:`step_pose`)

:class:`KinematicModel` holds a robot, its drive area and its control, and
tabulates :func:`cell_move` once for the discrete step.
"""

from __future__ import annotations

import math
import operator
from dataclasses import dataclass
from enum import IntEnum

from ..base.errors import ConfigError
from ..base.values import to_float

Pose = tuple[float, float, float]
"""``(x, y, theta)``: metres, metres, radians in ``(-pi, pi]``."""

TWO_PI = 2.0 * math.pi
_TIE_DIGITS = 9  # cell/bin offsets are rounded to 1e-9 before snapping


# ---------------------------------------------------------------- validation

def _positive(name: str, value: float) -> float:
    """Return ``value`` if it is a finite number > 0, else raise ConfigError."""
    v = to_float(value, name)
    if v <= 0.0:
        raise ConfigError(f"{name}={value!r} must be > 0")
    return v


def _integer(name: str, value: int, minimum: int) -> int:
    """Return ``value`` as an int if it is an integer >= ``minimum``."""
    if isinstance(value, bool):
        raise ConfigError(f"{name} must be an integer, got {value!r}")
    try:
        v = operator.index(value)
    except TypeError:
        raise ConfigError(f"{name} must be an integer, got {value!r}") from None
    if v < minimum:
        raise ConfigError(f"{name}={value!r} must be >= {minimum}")
    return v


# ---------------------------------------------------------------- parameters

@dataclass(frozen=True)
class SSMRParams:
    """Geometry of the skid-steer robot (defaults: the thesis's robot).

    ``r`` wheel radius, ``c`` half track (centre to wheel-contact line, left
    and right), ``a``/``b`` distances from the centre back/forward to the
    rear/front axle, ``x_icr`` body-x coordinate of the ICR, which must lie in
    ``[-a, b]``.  All in metres.  Raises :class:`ConfigError` (a ValueError)
    naming the bad value.
    """

    r: float = 0.03
    c: float = 0.065
    a: float = 0.055
    b: float = 0.055
    x_icr: float = 0.055

    def __post_init__(self) -> None:
        _positive("r", self.r)
        _positive("c", self.c)
        for name in ("a", "b"):
            if to_float(getattr(self, name), name) < 0.0:
                raise ConfigError(f"{name}={getattr(self, name)!r} must be >= 0")
        x_icr = to_float(self.x_icr, "x_icr")
        if not -self.a <= x_icr <= self.b:
            raise ConfigError(
                f"x_icr={self.x_icr!r} must lie in [-a, b] = [{-self.a}, {self.b}]")


# ---------------------------------------------------------------- kinematics

def body_velocity(omega_l: float, omega_r: float,
                  params: SSMRParams) -> tuple[float, float, float]:
    """Body-frame velocity from wheel speeds: the thesis's eqs. 2.11 and 2.12 (docs/ssmr.md, Equations).

    Args:
        omega_l: left wheel speed, rad/s (positive rolls the robot forward).
        omega_r: right wheel speed, rad/s.
        params: the robot's geometry.

    Returns:
        ``(v_x, v_y, omega)``: forward and lateral speed in m/s (``v_y = -x_icr omega``, the lateral
        slip), yaw rate in rad/s.

    >>> body_velocity(1.0, 1.0, SSMRParams())
    (0.03, -0.0, 0.0)
    """
    vx = params.r * (omega_l + omega_r) / 2.0
    omega = params.r * (-omega_l + omega_r) / (2.0 * params.c)
    vy = -params.x_icr * omega
    return vx, vy, omega


def wheel_speeds(vx: float, omega: float, params: SSMRParams) -> tuple[float, float]:
    """Wheel speeds giving a forward speed and a yaw rate: eq. 2.11 inverted.

    Args:
        vx: forward speed, m/s.
        omega: yaw rate, rad/s.
        params: the robot's geometry.

    Returns:
        ``(omega_l, omega_r)`` in rad/s.  ``v_y`` is not a free input: it follows from ``omega``
        by eq. 2.12.
    """
    omega_l = (vx - params.c * omega) / params.r
    omega_r = (vx + params.c * omega) / params.r
    return omega_l, omega_r


def side_velocities(vx: float, omega: float,
                    params: SSMRParams) -> tuple[float, float, float, float]:
    """The speeds of the wheel pairs and the axles: the thesis's eq. 2.10.

    Args:
        vx: forward speed, m/s.
        omega: yaw rate, rad/s.
        params: the robot's geometry.

    Returns:
        ``(V_L, V_R, V_F, V_B)`` in m/s: the longitudinal speeds of the left/right wheel pairs
        and the lateral (body-y) skid speeds of the front/back axles.
    """
    return (vx - params.c * omega,
            vx + params.c * omega,
            (-params.x_icr + params.b) * omega,
            (-params.x_icr - params.a) * omega)


def world_velocity(omega_l: float, omega_r: float, theta: float,
                   params: SSMRParams) -> tuple[float, float, float]:
    """World-frame velocity: the body velocity rotated by the heading, the thesis's eq. 2.13.

    Args:
        omega_l: left wheel speed, rad/s.
        omega_r: right wheel speed, rad/s.
        theta: heading, rad.
        params: the robot's geometry.

    Returns:
        ``(x_dot, y_dot, theta_dot)`` in m/s, m/s, rad/s.
    """
    vx, vy, omega = body_velocity(omega_l, omega_r, params)
    cos_t, sin_t = math.cos(theta), math.sin(theta)
    return cos_t * vx - sin_t * vy, sin_t * vx + cos_t * vy, omega


def wrap_angle(theta: float) -> float:
    """``theta`` wrapped to ``(-pi, pi]``.

    >>> wrap_angle(-math.pi) == math.pi
    True
    """
    wrapped = math.remainder(theta, TWO_PI)
    return math.pi if wrapped <= -math.pi else wrapped


def arc_step(pose: Pose, velocity: tuple[float, float, float], step_time: float) -> Pose:
    """Pose after ``step_time`` at a constant body velocity: the exact solution of eq. 2.13.

    A circular arc about the ICR, a straight line when ``omega == 0`` (docs/ssmr.md,
    "Exact integration"; with ``v_y = 0`` it is the arc of Thrun, Burgard & Fox,
    *Probabilistic Robotics*, section 5.3).

    Args:
        pose: ``(x, y, theta)`` in metres and radians.
        velocity: body-frame ``(v_x, v_y, omega)`` in m/s and rad/s (:func:`body_velocity`).
        step_time: seconds.

    Returns:
        The pose ``step_time`` later; its theta is ``theta + omega step_time``, not wrapped
        (:func:`integrate` wraps it).
    """
    x, y, theta = pose
    vx, vy, omega = velocity
    half = 0.5 * omega * step_time
    chord_t = step_time if half == 0.0 else step_time * math.sin(half) / half
    mid = theta + half
    cos_m, sin_m = math.cos(mid), math.sin(mid)
    return (x + chord_t * (vx * cos_m - vy * sin_m), y + chord_t * (vx * sin_m + vy * cos_m),
            theta + omega * step_time)


def integrate(pose: Pose, omega_l: float, omega_r: float, dt: float,
              params: SSMRParams, substeps: int = 1) -> Pose:
    """Pose after holding wheel speeds for ``dt`` seconds: :func:`body_velocity`, then :func:`arc_step`.

    The exact closed form (docs/ssmr.md, "Exact integration"): an arc about the
    ICR when ``omega != 0``, a straight line when ``omega == 0``, with the
    constant lateral slip ``v_y`` rotating with the body.  Since the solution
    is exact, ``substeps`` only changes round-off; it is kept for callers that
    want intermediate poses to agree with a stepped simulation.

    Args:
        pose: ``(x, y, theta)`` in metres and radians.
        omega_l: left wheel speed, rad/s.
        omega_r: right wheel speed, rad/s.
        dt: seconds, >= 0.
        params: the robot's geometry.
        substeps: equal sub-intervals, >= 1.

    Returns:
        The pose ``dt`` later, theta wrapped to ``(-pi, pi]``; the position is not clipped to
        any drive area.  A bad input raises :class:`ConfigError` naming it.
    """
    x, y, theta = (to_float(v, name) for name, v in zip(("x", "y", "theta"), pose))
    dt = to_float(dt, "dt")
    if dt < 0.0:
        raise ConfigError(f"dt={dt!r} must be >= 0")
    steps = _integer("substeps", substeps, 1)
    vx, vy, omega = body_velocity(to_float(omega_l, "omega_l"), to_float(omega_r, "omega_r"), params)
    h = dt / steps
    for _ in range(steps):
        x, y, theta = arc_step((x, y, theta), (vx, vy, omega), h)
    return x, y, wrap_angle(theta)


# ---------------------------------------------------------------- the grid

@dataclass(frozen=True)
class DriveArea:
    """The area the robot drives in: a ``width_m x height_m`` rectangle split into ``rows x cols`` cells.

    ``(0, 0)`` metres is the lower-left corner; row 0 is the top row.
    ``heading_bins`` is the number of discrete headings (docs/ssmr.md, Discretisation).
    """

    width_m: float = 4.0
    height_m: float = 4.0
    rows: int = 25
    cols: int = 25
    heading_bins: int = 8

    def __post_init__(self) -> None:
        _positive("width_m", self.width_m)
        _positive("height_m", self.height_m)
        _integer("rows", self.rows, 1)
        _integer("cols", self.cols, 1)
        _integer("heading_bins", self.heading_bins, 1)

    @classmethod
    def from_cells(cls, rows: int, cols: int, cell_m: float = 0.16,
                   heading_bins: int = 8) -> "DriveArea":
        """A drive area of ``rows x cols`` square cells of side ``cell_m`` metres."""
        cell_m = _positive("cell_m", cell_m)
        return cls(width_m=_integer("cols", cols, 1) * cell_m,
                   height_m=_integer("rows", rows, 1) * cell_m,
                   rows=rows, cols=cols, heading_bins=heading_bins)

    @property
    def cell_w(self) -> float:
        """Cell width (along x), metres."""
        return self.width_m / self.cols

    @property
    def cell_h(self) -> float:
        """Cell height (along y), metres."""
        return self.height_m / self.rows

    def contains(self, row: int, col: int) -> bool:
        """Whether ``(row, col)`` is a cell of the drive area."""
        return 0 <= row < self.rows and 0 <= col < self.cols


def pose_to_cell(x: float, y: float, area: DriveArea,
                 clip: bool = False) -> tuple[int, int]:
    """The cell containing a point (docs/ssmr.md, Discretisation).

    Args:
        x: metres from the drive area's left edge.
        y: metres from its bottom edge.
        area: the drive area.
        clip: map a point outside the area to the nearest cell instead of raising.

    Returns:
        ``(row, col)``, row 0 the top row.  Points on the closed far edges (``x == width_m``,
        ``y == height_m``) belong to the last column / top row; a point outside the area
        raises :class:`ConfigError` unless ``clip``.

    >>> pose_to_cell(2.5, 3.5, DriveArea())
    (3, 15)
    """
    x, y = to_float(x, "x"), to_float(y, "y")
    if not clip and not (0.0 <= x <= area.width_m and 0.0 <= y <= area.height_m):
        raise ConfigError(
            f"point ({x!r}, {y!r}) is outside the {area.width_m} x {area.height_m} m drive area")
    col = min(max(math.floor(x / area.cell_w), 0), area.cols - 1)
    y_index = min(max(math.floor(y / area.cell_h), 0), area.rows - 1)
    return area.rows - 1 - y_index, col


def cell_center(row: int, col: int, area: DriveArea) -> tuple[float, float]:
    """Centre ``(x, y)`` in metres of cell ``(row, col)`` of ``area`` (ConfigError if it has no such cell).

    >>> cell_center(24, 0, DriveArea())
    (0.08, 0.08)
    """
    if not area.contains(row, col):
        raise ConfigError(
            f"cell ({row!r}, {col!r}) is outside the {area.rows}x{area.cols} drive area")
    return (col + 0.5) * area.cell_w, (area.rows - 1 - row + 0.5) * area.cell_h


def heading_bin(theta: float, bins: int) -> int:
    """Heading bin in ``[0, bins)`` of ``theta``; bin 0 centred on east, CCW.

    >>> heading_bin(math.pi / 2, 8)
    2
    """
    bins = _integer("bins", bins, 1)
    width = TWO_PI / bins
    return math.floor(wrap_angle(to_float(theta, "theta")) / width + 0.5) % bins


def bin_heading(hbin: int, bins: int) -> float:
    """Centre heading (radians in ``(-pi, pi]``) of bin ``hbin``."""
    bins = _integer("bins", bins, 1)
    if not 0 <= hbin < bins:
        raise ConfigError(f"heading bin {hbin!r} is outside [0, {bins})")
    return wrap_angle(hbin * TWO_PI / bins)


# ---------------------------------------------------------------- actions

class SSMRAction(IntEnum):
    """The thesis's four wheel-speed commands (values are action indices)."""

    FORWARD = 0
    BACKWARD = 1
    SPIN_LEFT = 2
    SPIN_RIGHT = 3


@dataclass(frozen=True)
class SSMRControl:
    """How an action is executed: wheel-speed magnitudes (rad/s) held for ``period_s``."""

    period_s: float
    wheel_speed_fwd: float
    wheel_speed_spin: float

    def __post_init__(self) -> None:
        _positive("period_s", self.period_s)
        _positive("wheel_speed_fwd", self.wheel_speed_fwd)
        _positive("wheel_speed_spin", self.wheel_speed_spin)


def as_action(action: SSMRAction | int) -> SSMRAction:
    """``action`` as an :class:`SSMRAction`, or ConfigError naming it."""
    try:
        return SSMRAction(action)
    except ValueError:
        raise ConfigError(
            f"action={action!r} is not one of {[int(a) for a in SSMRAction]}") from None


def action_wheel_speeds(action: SSMRAction | int,
                        control: SSMRControl) -> tuple[float, float]:
    """``(omega_l, omega_r)`` commanded by ``action`` (docs/ssmr.md, Actions: the thesis's four commands)."""
    w, s = control.wheel_speed_fwd, control.wheel_speed_spin
    action = as_action(action)
    if action is SSMRAction.FORWARD:
        return w, w
    if action is SSMRAction.BACKWARD:
        return -w, -w
    if action is SSMRAction.SPIN_LEFT:
        return -s, s
    return s, -s


def default_control(area: DriveArea, params: SSMRParams, bins: int | None = None,
                    period_s: float = 1.0) -> SSMRControl:
    """Control making each action one grid move (docs/ssmr.md, Actions and the default control).

    FORWARD/BACKWARD travel ``min(cell_w, cell_h)`` in one period (exactly
    one cell on square cells); a spin turns exactly ``2 pi / bins``
    (``bins`` defaults to ``area.heading_bins``).
    """
    bins = area.heading_bins if bins is None else _integer("bins", bins, 1)
    period_s = _positive("period_s", period_s)
    step_m = min(area.cell_w, area.cell_h)
    return SSMRControl(period_s=period_s,
                       wheel_speed_fwd=step_m / (params.r * period_s),
                       wheel_speed_spin=(TWO_PI / bins) * params.c / (params.r * period_s))


# ---------------------------------------------------------------- the model

def _snap_offset(offset: float) -> int:
    """Whole cells/bins moved by an offset measured from a centre (ties go up)."""
    return math.floor(round(offset, _TIE_DIGITS) + 0.5)


def step_pose(pose: Pose, action: SSMRAction | int, params: SSMRParams, control: SSMRControl) -> Pose:
    """The continuous pose one control period after ``action`` (no snapping): :func:`integrate`.

    Args:
        pose: ``(x, y, theta)`` in metres and radians.
        action: an :class:`SSMRAction` (or its index).
        params: the robot's geometry.
        control: the wheel speeds and the period of the actions.

    Returns:
        The pose ``control.period_s`` later, theta wrapped to ``(-pi, pi]``.
    """
    omega_l, omega_r = action_wheel_speeds(action, control)
    return integrate(pose, omega_l, omega_r, control.period_s, params)


def cell_move(hbin: int, action: SSMRAction | int, area: DriveArea, params: SSMRParams,
              control: SSMRControl) -> tuple[int, int, int]:
    """The discrete move of ``action`` from a cell centre facing bin ``hbin`` (docs/ssmr.md, The discrete step).

    The action is integrated exactly for one period from the centre, then snapped to a cell
    centre and a bin centre; a spin's lateral slip is discarded (the cell is kept).

    Args:
        hbin: the heading bin, in ``[0, area.heading_bins)``.
        action: an :class:`SSMRAction` (or its index).
        area: the drive area (its cell sizes and heading bins).
        params: the robot's geometry.
        control: the wheel speeds and the period of the actions.

    Returns:
        ``(d_row, d_col, d_bin)``: cells down, cells right, bins counter-clockwise.
    """
    bins = _integer("heading_bins", area.heading_bins, 2)
    theta = bin_heading(hbin, bins)
    omega_l, omega_r = action_wheel_speeds(action, control)
    dt = control.period_s
    d_bin = _snap_offset(body_velocity(omega_l, omega_r, params)[2] * dt / (TWO_PI / bins))
    if action in (SSMRAction.SPIN_LEFT, SSMRAction.SPIN_RIGHT):
        return 0, 0, d_bin  # lateral slip discarded: snap back to the cell
    dx, dy, _ = integrate((0.0, 0.0, theta), omega_l, omega_r, dt, params)
    return -_snap_offset(dy / area.cell_h), _snap_offset(dx / area.cell_w), d_bin


class KinematicModel:
    """Continuous and discrete steps of the SSMR on a :class:`DriveArea`.

    ``control`` defaults to :func:`default_control`.  The discrete heading
    uses ``area.heading_bins`` (at least 2).  Construction raises
    :class:`ConfigError` unless every action changes the discrete state from
    every heading bin (FORWARD/BACKWARD leave the cell, spins change the bin).
    """

    def __init__(self, area: DriveArea, params: SSMRParams,
                 control: SSMRControl | None = None) -> None:
        self._area = area
        self._params = params
        self._bins = _integer("heading_bins", area.heading_bins, 2)
        self._control = default_control(area, params) if control is None else control
        self._moves = self._move_table()

    @property
    def area(self) -> DriveArea:
        return self._area

    @property
    def params(self) -> SSMRParams:
        return self._params

    @property
    def control(self) -> SSMRControl:
        return self._control

    def step_pose(self, pose: Pose, action: SSMRAction | int) -> Pose:
        """Continuous pose after one control period of ``action`` (no snapping): :func:`step_pose`."""
        return step_pose(pose, action, self._params, self._control)

    def step_discrete(self, row: int, col: int, hbin: int,
                      action: SSMRAction | int) -> tuple[int, int, int]:
        """Discrete state after ``action`` from ``(row, col, hbin)``.

        The returned cell may lie outside the drive area (a move off the edge);
        check it with :meth:`DriveArea.contains` and against obstacles.
        """
        if not self._area.contains(row, col):
            area = self._area
            raise ConfigError(
                f"cell ({row!r}, {col!r}) is outside the {area.rows}x{area.cols} drive area")
        if not 0 <= hbin < self._bins:
            raise ConfigError(f"heading bin {hbin!r} is outside [0, {self._bins})")
        d_row, d_col, d_bin = self._moves[hbin][as_action(action)]
        return row + d_row, col + d_col, (hbin + d_bin) % self._bins

    def pose_to_state(self, pose: Pose, clip: bool = False) -> tuple[int, int, int]:
        """``(row, col, heading_bin)`` of a continuous pose."""
        row, col = pose_to_cell(pose[0], pose[1], self._area, clip=clip)
        return row, col, heading_bin(pose[2], self._bins)

    def state_to_pose(self, row: int, col: int, hbin: int) -> Pose:
        """The pose the discrete state stands for: cell centre, bin centre."""
        x, y = cell_center(row, col, self._area)
        return x, y, bin_heading(hbin, self._bins)

    def _move_table(self) -> list[dict[SSMRAction, tuple[int, int, int]]]:
        """The :func:`cell_move` of every (bin, action); checks each changes the state."""
        table = []
        for hbin in range(self._bins):
            moves = {action: cell_move(hbin, action, self._area, self._params, self._control) for action in SSMRAction}
            for action, (d_row, d_col, d_bin) in moves.items():
                if (d_row, d_col) == (0, 0) and d_bin % self._bins == 0:
                    raise ConfigError(
                        f"{action.name} from heading bin {hbin} leaves the discrete state "
                        f"unchanged with {self._control}; use default_control()")
            table.append(moves)
        return table
