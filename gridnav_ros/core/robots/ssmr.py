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

This module is the robot model of the *kinematic* grid world: a continuous
skid-steer model (the thesis's section 2.2.2, equations 2.10-2.13) plus the
rules that turn its poses into discrete grid states ``(row, col, heading_bin)``.
It is pure Python (``math`` only), has no global state and never imports
``rclpy``.

Units and conventions (REP-103)
-------------------------------
* Lengths in metres, times in seconds, angles in radians, wheel speeds in
  rad/s.
* World frame: ``x`` points east (right on a printed map), ``y`` points north
  (up on a printed map), ``theta`` is measured counter-clockwise from ``+x``
  and is always returned wrapped to ``(-pi, pi]``.
* Body frame: ``x`` forward, ``y`` to the robot's left, yaw rate ``omega``
  positive counter-clockwise.  ``omega_l``/``omega_r`` are the left/right
  wheel angular speeds (both wheels of a side turn together), positive when
  the wheel rolls the robot forward.
* A pose is the tuple ``(x, y, theta)``; ``(x, y)`` is the centre of mass,
  measured from the lower-left corner of the arena.

Equations (parameters in :class:`SSMRParams`)
---------------------------------------------
Wheel speeds to body velocities, eq. 2.11, and the lateral-slip constraint,
eq. 2.12::

    v_x   = r (omega_l + omega_r) / 2
    omega = r (-omega_l + omega_r) / (2 c)
    v_y   = -x_icr * omega                 (x_icr in [-a, b])

``x_icr`` is the body-frame x coordinate of the instantaneous centre of
rotation (ICR): with ``x_icr > 0`` the robot pivots about a point ahead of its
centre, so even a spin in place (``v_x = 0``) slides the centre sideways.

Side velocities, eq. 2.10 (``V_L``, ``V_R``: longitudinal speeds of the left
and right wheel pairs; ``V_F``, ``V_B``: lateral skid speeds of the front and
back axles)::

    V_L = v_x - c omega       V_F = (b - x_icr) omega
    V_R = v_x + c omega       V_B = (-x_icr - a) omega

World-frame velocities, eq. 2.13 (rotation of ``(v_x, v_y)`` by ``theta``)::

    x_dot     = cos(theta) v_x - sin(theta) v_y
    y_dot     = sin(theta) v_x + cos(theta) v_y
    theta_dot = omega

Note: the thesis's code listing writes ``vy = Xicr * omega``; this module
follows its equations 2.12/2.13 (``v_y = -x_icr * omega``), which also agree
with the geometry of eq. 2.10 (the lateral speed of the body point at
``x = x_icr`` is zero).

Integration (:func:`integrate`).  For wheel speeds held constant over ``dt``
the body velocities ``(v_x, v_y, omega)`` are constant and eq. 2.13 has the
exact solution, with ``h = omega dt / 2`` and ``theta_m = theta + h``::

    k       = dt * sin(h) / h          (k = dt when omega == 0)
    x'      = x + k (v_x cos(theta_m) - v_y sin(theta_m))
    y'      = y + k (v_x sin(theta_m) + v_y cos(theta_m))
    theta'  = theta + omega dt

i.e. a circular arc about the ICR (a chord of length ``k |v|``), which reduces
to the straight line ``x' = x + v_x dt cos(theta)`` when ``omega == 0``.  No
Euler error: a straight run over ``t`` covers exactly ``v_x t``, and a spin in
place with ``x_icr = 0`` leaves the centre exactly where it was (with
``x_icr != 0`` the centre moves on a circle of radius ``|x_icr|`` about the
ICR: a spin by ``dtheta`` displaces it by ``2 |x_icr| sin(dtheta / 2)``).

Discretisation (:class:`Arena`)
-------------------------------
The arena is ``width_m x height_m`` metres split into ``rows x cols`` cells of
``cell_w = width_m / cols`` by ``cell_h = height_m / rows``.  Row 0 is the TOP
row of the map as printed (as in :mod:`gridnav_ros.core.worlds.grid`), so::

    col = floor(x / cell_w)
    row = rows - 1 - floor(y / cell_h)

A point on a cell boundary belongs to the cell to its right / above it (the
far edges ``x = width_m`` and ``y = height_m`` belong to the last column /
top row).  Headings are split into ``heading_bins`` equal sectors; bin 0 is
centred on ``theta = 0`` (east) and bins increase counter-clockwise::

    bin = floor(theta / (2 pi / bins) + 1/2) mod bins

With 8 bins: 0 = east, 2 = north, 4 = west, 6 = south; bin ``k`` covers
``[(k - 1/2) 45 deg, (k + 1/2) 45 deg)``.

Example: on the default 4 m x 4 m arena with 25 x 25 cells (0.16 m cells) and
8 heading bins, ``x = 2.5 m, y = 3.5 m, theta = 90 deg`` maps to
``col = floor(2.5 / 0.16) = 15``, ``row = 24 - floor(3.5 / 0.16) = 24 - 21 = 3``
and ``bin = 2``: the state ``(3, 15, 2)``, i.e. row 3 from the top, column 15,
facing north.  (The thesis reports ``(15, 21, 5)`` for this pose: it lists
``x`` first, counts ``y`` from the bottom and uses 20 heading sectors with
edges, not centres, at 0; the cell is the same.)

Actions and the default control (:func:`default_control`)
---------------------------------------------------------
The thesis's four wheel-speed commands, each held for one control period
``T = period_s``:

==================  ============================  ==============================
action              wheel speeds                  motion
==================  ============================  ==============================
``FORWARD``         ``omega_l = omega_r = +w``    straight, ``v_x = +r w``
``BACKWARD``        ``omega_l = omega_r = -w``    straight, ``v_x = -r w``
``SPIN_LEFT``       ``omega_r = -omega_l = +s``   in place, ``omega = +r s / c``
``SPIN_RIGHT``      ``omega_l = -omega_r = +s``   in place, ``omega = -r s / c``
==================  ============================  ==============================

:func:`default_control` picks ``T = 1 s`` and derives the speeds from the
arena so that one action is one grid move:

* ``w = L / (r T)`` with ``L = min(cell_w, cell_h)``: FORWARD/BACKWARD cover
  exactly one cell length in one period.  On square cells, starting from a
  cell centre along an axis-aligned heading, the robot lands exactly on the
  neighbouring cell centre.
* ``s = (2 pi / bins) c / (r T)``: a spin turns exactly one heading bin.

For the defaults (r = 0.03 m, c = 0.065 m, 0.16 m cells, 8 bins) this gives
``w = 5.333 rad/s`` (``v_x = 0.16 m/s``) and ``s = 1.702 rad/s``
(``omega = 45 deg/s``).  ``T = 1 s`` was picked because it keeps the numbers
readable and puts the spin speed at the thesis's 1.7 rad/s (its listing uses
1.7 rad/s for all four commands; with one shared speed a forward step could
not be one cell while a spin is one bin).  Any other period gives the same
discrete world (pass ``period_s``).  On non-square cells a step is the
shorter cell side, so moves along the longer side are not exact; cells of
aspect ratio 2 or more are rejected by :class:`KinematicModel` because a
step would then not leave the cell.

The discrete step (:class:`KinematicModel`)
-------------------------------------------
The discrete state is a deterministic function of the previous state and the
action: the robot is placed at the centre of its cell facing the centre of its
heading bin, the action is integrated exactly for one period, and the result
is snapped back to a cell centre and a bin centre:

* FORWARD/BACKWARD: the new cell is the one the continuous pose lands in
  (``omega == 0`` exactly, so the heading bin is unchanged).  Along the four
  axis headings that is the 4-neighbour.  Along a diagonal bin (45 deg on
  square cells) the robot moves ``L`` at 45 deg, i.e. ``0.71`` cells along
  each axis, and lands in the diagonal neighbour: the discrete robot makes a
  king's move of ``sqrt(2)`` cells while the continuous robot travelled one
  cell length; the snap absorbs the difference.  Other bin counts give other
  neighbours; :class:`KinematicModel` checks that every move leaves the cell.
* SPIN_LEFT/SPIN_RIGHT: the bin changes by +1/-1 and the cell is kept.  The
  lateral-slip displacement of the thesis's model (``2 |x_icr| sin(pi/8) =
  4.2 cm`` for the defaults, about a quarter cell) is reported by
  :meth:`KinematicModel.step_pose` but discarded by the discrete step, which
  snaps the robot back to its cell centre.

Because the grid is uniform, the move in cells depends only on the heading
bin and the action; :class:`KinematicModel` computes that table once (ties
exactly on a cell boundary go to the cell to the right / above, as in
:func:`pose_to_cell`), so the discrete world is the same everywhere on the
map.  The caller checks the target cell for obstacles and for leaving the
arena (:meth:`Arena.contains`).
"""

from __future__ import annotations

import math
import operator
from dataclasses import dataclass
from enum import IntEnum

from ..base.errors import ConfigError

Pose = tuple[float, float, float]
"""``(x, y, theta)``: metres, metres, radians in ``(-pi, pi]``."""

TWO_PI = 2.0 * math.pi
_TIE_DIGITS = 9  # cell/bin offsets are rounded to 1e-9 before snapping


# ---------------------------------------------------------------- validation

def _finite(name: str, value: float) -> float:
    """Return ``value`` as a float, or raise ConfigError if it is not finite."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ConfigError(f"{name}={value!r} must be finite")
    return v


def _positive(name: str, value: float) -> float:
    """Return ``value`` if it is a finite number > 0, else raise ConfigError."""
    v = _finite(name, value)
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
            if _finite(name, getattr(self, name)) < 0.0:
                raise ConfigError(f"{name}={getattr(self, name)!r} must be >= 0")
        x_icr = _finite("x_icr", self.x_icr)
        if not -self.a <= x_icr <= self.b:
            raise ConfigError(
                f"x_icr={self.x_icr!r} must lie in [-a, b] = [{-self.a}, {self.b}]")


# ---------------------------------------------------------------- kinematics

def body_velocity(omega_l: float, omega_r: float,
                  params: SSMRParams) -> tuple[float, float, float]:
    """Body-frame ``(v_x, v_y, omega)`` from wheel speeds (eqs. 2.11, 2.12).

    >>> body_velocity(1.0, 1.0, SSMRParams())
    (0.03, -0.0, 0.0)
    """
    vx = params.r * (omega_l + omega_r) / 2.0
    omega = params.r * (-omega_l + omega_r) / (2.0 * params.c)
    vy = -params.x_icr * omega
    return vx, vy, omega


def wheel_speeds(vx: float, omega: float, params: SSMRParams) -> tuple[float, float]:
    """Wheel speeds ``(omega_l, omega_r)`` giving ``(v_x, omega)``: eq. 2.11 inverted.

    ``v_y`` is not a free input: it follows from ``omega`` by eq. 2.12.
    """
    omega_l = (vx - params.c * omega) / params.r
    omega_r = (vx + params.c * omega) / params.r
    return omega_l, omega_r


def side_velocities(vx: float, omega: float,
                    params: SSMRParams) -> tuple[float, float, float, float]:
    """``(V_L, V_R, V_F, V_B)`` of eq. 2.10, in m/s.

    ``V_L``/``V_R`` are the longitudinal speeds of the left/right wheel
    pairs; ``V_F``/``V_B`` the lateral (body-y) skid speeds of the front/back
    axles.
    """
    return (vx - params.c * omega,
            vx + params.c * omega,
            (-params.x_icr + params.b) * omega,
            (-params.x_icr - params.a) * omega)


def world_velocity(omega_l: float, omega_r: float, theta: float,
                   params: SSMRParams) -> tuple[float, float, float]:
    """World-frame ``(x_dot, y_dot, theta_dot)`` at heading ``theta`` (eq. 2.13)."""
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


def _arc(theta: float, vx: float, vy: float, omega: float,
         dt: float) -> tuple[float, float]:
    """Exact displacement ``(dx, dy)`` over ``dt`` at constant body velocities."""
    half = 0.5 * omega * dt
    chord_t = dt if half == 0.0 else dt * math.sin(half) / half
    mid = theta + half
    cos_m, sin_m = math.cos(mid), math.sin(mid)
    return chord_t * (vx * cos_m - vy * sin_m), chord_t * (vx * sin_m + vy * cos_m)


def integrate(pose: Pose, omega_l: float, omega_r: float, dt: float,
              params: SSMRParams, substeps: int = 1) -> Pose:
    """Pose after holding wheel speeds ``(omega_l, omega_r)`` for ``dt`` seconds.

    Uses the exact closed form (see the module docstring): an arc about the
    ICR when ``omega != 0``, a straight line when ``omega == 0``, with the
    constant lateral slip ``v_y`` rotating with the body.  Since the solution
    is exact, ``substeps`` (>= 1 equal sub-intervals) only changes round-off;
    it is kept for callers that want intermediate poses to agree with a
    stepped simulation.  The result's theta is wrapped to ``(-pi, pi]``; the
    position is not clipped to any arena.
    """
    x, y, theta = (_finite(name, v) for name, v in zip(("x", "y", "theta"), pose))
    dt = _finite("dt", dt)
    if dt < 0.0:
        raise ConfigError(f"dt={dt!r} must be >= 0")
    steps = _integer("substeps", substeps, 1)
    vx, vy, omega = body_velocity(_finite("omega_l", omega_l),
                                  _finite("omega_r", omega_r), params)
    h = dt / steps
    for _ in range(steps):
        dx, dy = _arc(theta, vx, vy, omega, h)
        x, y, theta = x + dx, y + dy, theta + omega * h
    return x, y, wrap_angle(theta)


# ---------------------------------------------------------------- the grid

@dataclass(frozen=True)
class Arena:
    """A ``width_m x height_m`` rectangle split into ``rows x cols`` cells.

    ``(0, 0)`` metres is the lower-left corner; row 0 is the top row.
    ``heading_bins`` is the number of discrete headings.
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
                   heading_bins: int = 8) -> "Arena":
        """An arena of ``rows x cols`` square cells of side ``cell_m`` metres."""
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
        """Whether ``(row, col)`` is a cell of the arena."""
        return 0 <= row < self.rows and 0 <= col < self.cols


def pose_to_cell(x: float, y: float, arena: Arena,
                 clip: bool = False) -> tuple[int, int]:
    """The ``(row, col)`` containing point ``(x, y)``; row 0 is the top row.

    Points on the closed far edges (``x == width_m``, ``y == height_m``)
    belong to the last column / top row.  A point outside the arena raises
    :class:`ConfigError`, unless ``clip`` is true, which maps it to the
    nearest cell.

    >>> pose_to_cell(2.5, 3.5, Arena())
    (3, 15)
    """
    x, y = _finite("x", x), _finite("y", y)
    if not clip and not (0.0 <= x <= arena.width_m and 0.0 <= y <= arena.height_m):
        raise ConfigError(
            f"point ({x!r}, {y!r}) is outside the {arena.width_m} x {arena.height_m} m arena")
    col = min(max(math.floor(x / arena.cell_w), 0), arena.cols - 1)
    y_index = min(max(math.floor(y / arena.cell_h), 0), arena.rows - 1)
    return arena.rows - 1 - y_index, col


def cell_center(row: int, col: int, arena: Arena) -> tuple[float, float]:
    """Centre ``(x, y)`` in metres of cell ``(row, col)``.

    >>> cell_center(24, 0, Arena())
    (0.08, 0.08)
    """
    if not arena.contains(row, col):
        raise ConfigError(
            f"cell ({row!r}, {col!r}) is outside the {arena.rows}x{arena.cols} arena")
    return (col + 0.5) * arena.cell_w, (arena.rows - 1 - row + 0.5) * arena.cell_h


def heading_bin(theta: float, bins: int) -> int:
    """Heading bin in ``[0, bins)`` of ``theta``; bin 0 centred on east, CCW.

    >>> heading_bin(math.pi / 2, 8)
    2
    """
    bins = _integer("bins", bins, 1)
    width = TWO_PI / bins
    return math.floor(wrap_angle(_finite("theta", theta)) / width + 0.5) % bins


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
    """``(omega_l, omega_r)`` commanded by ``action``."""
    w, s = control.wheel_speed_fwd, control.wheel_speed_spin
    action = as_action(action)
    if action is SSMRAction.FORWARD:
        return w, w
    if action is SSMRAction.BACKWARD:
        return -w, -w
    if action is SSMRAction.SPIN_LEFT:
        return -s, s
    return s, -s


def default_control(arena: Arena, params: SSMRParams, bins: int | None = None,
                    period_s: float = 1.0) -> SSMRControl:
    """Control making each action one grid move (see the module docstring).

    FORWARD/BACKWARD travel ``min(cell_w, cell_h)`` in one period (exactly
    one cell on square cells); a spin turns exactly ``2 pi / bins``
    (``bins`` defaults to ``arena.heading_bins``).
    """
    bins = arena.heading_bins if bins is None else _integer("bins", bins, 1)
    period_s = _positive("period_s", period_s)
    step_m = min(arena.cell_w, arena.cell_h)
    return SSMRControl(period_s=period_s,
                       wheel_speed_fwd=step_m / (params.r * period_s),
                       wheel_speed_spin=(TWO_PI / bins) * params.c / (params.r * period_s))


# ---------------------------------------------------------------- the model

def _snap_offset(offset: float) -> int:
    """Whole cells/bins moved by an offset measured from a centre (ties go up)."""
    return math.floor(round(offset, _TIE_DIGITS) + 0.5)


class KinematicModel:
    """Continuous and discrete steps of the SSMR on an :class:`Arena`.

    ``control`` defaults to :func:`default_control`.  The discrete heading
    uses ``arena.heading_bins`` (at least 2).  Construction raises
    :class:`ConfigError` unless every action changes the discrete state from
    every heading bin (FORWARD/BACKWARD leave the cell, spins change the bin).
    """

    def __init__(self, arena: Arena, params: SSMRParams,
                 control: SSMRControl | None = None) -> None:
        self._arena = arena
        self._params = params
        self._bins = _integer("heading_bins", arena.heading_bins, 2)
        self._control = default_control(arena, params) if control is None else control
        self._moves = self._move_table()

    @property
    def arena(self) -> Arena:
        return self._arena

    @property
    def params(self) -> SSMRParams:
        return self._params

    @property
    def control(self) -> SSMRControl:
        return self._control

    def step_pose(self, pose: Pose, action: SSMRAction | int) -> Pose:
        """Continuous pose after one control period of ``action`` (no snapping)."""
        omega_l, omega_r = action_wheel_speeds(action, self._control)
        return integrate(pose, omega_l, omega_r, self._control.period_s, self._params)

    def step_discrete(self, row: int, col: int, hbin: int,
                      action: SSMRAction | int) -> tuple[int, int, int]:
        """Discrete state after ``action`` from ``(row, col, hbin)``.

        The returned cell may lie outside the arena (a move off the edge);
        check it with :meth:`Arena.contains` and against obstacles.
        """
        if not self._arena.contains(row, col):
            arena = self._arena
            raise ConfigError(
                f"cell ({row!r}, {col!r}) is outside the {arena.rows}x{arena.cols} arena")
        if not 0 <= hbin < self._bins:
            raise ConfigError(f"heading bin {hbin!r} is outside [0, {self._bins})")
        d_row, d_col, d_bin = self._moves[hbin][as_action(action)]
        return row + d_row, col + d_col, (hbin + d_bin) % self._bins

    def pose_to_state(self, pose: Pose, clip: bool = False) -> tuple[int, int, int]:
        """``(row, col, heading_bin)`` of a continuous pose."""
        row, col = pose_to_cell(pose[0], pose[1], self._arena, clip=clip)
        return row, col, heading_bin(pose[2], self._bins)

    def state_to_pose(self, row: int, col: int, hbin: int) -> Pose:
        """The pose the discrete state stands for: cell centre, bin centre."""
        x, y = cell_center(row, col, self._arena)
        return x, y, bin_heading(hbin, self._bins)

    def _move(self, hbin: int, action: SSMRAction) -> tuple[int, int, int]:
        """``(d_row, d_col, d_bin)`` of ``action`` from a centre facing bin ``hbin``."""
        theta = bin_heading(hbin, self._bins)
        omega_l, omega_r = action_wheel_speeds(action, self._control)
        dt = self._control.period_s
        d_bin = _snap_offset(body_velocity(omega_l, omega_r, self._params)[2] * dt
                             / (TWO_PI / self._bins))
        if action in (SSMRAction.SPIN_LEFT, SSMRAction.SPIN_RIGHT):
            return 0, 0, d_bin  # lateral slip discarded: snap back to the cell
        dx, dy, _ = integrate((0.0, 0.0, theta), omega_l, omega_r, dt, self._params)
        return (-_snap_offset(dy / self._arena.cell_h),
                _snap_offset(dx / self._arena.cell_w), d_bin)

    def _move_table(self) -> list[dict[SSMRAction, tuple[int, int, int]]]:
        """The move of every (bin, action); checks each changes the state."""
        table = []
        for hbin in range(self._bins):
            moves = {action: self._move(hbin, action) for action in SSMRAction}
            for action, (d_row, d_col, d_bin) in moves.items():
                if (d_row, d_col) == (0, 0) and d_bin % self._bins == 0:
                    raise ConfigError(
                        f"{action.name} from heading bin {hbin} leaves the discrete state "
                        f"unchanged with {self._control}; use default_control()")
            table.append(moves)
        return table
