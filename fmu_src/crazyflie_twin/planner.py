"""The high-level commander's planning state machine (src/modules/src/planner.c): takeoff, land, go_to (and
the 2026.08 linear go_to and spiral), stop, disable, and the current goal.

Only on-board planned trajectories (one 7th-order piece) are modelled; uploaded trajectories are not. States
and acceptance rules: docs/FIRMWARE.md §17.4.
"""

from __future__ import annotations

import numpy as np

from .libm import cosf, sinf
from .math3d import (
    M_PI_F,
    VZERO,
    ZERO,
    normalize_radians,
    shortest_signed_angle_radians,
    vadd,
    vdiv,
    vsub,
)
from .pptraj import (
    PiecewiseTraj,
    TrajEval,
    piecewise_eval,
    piecewise_plan_7th_order_no_jerk,
    traj_eval_invalid,
)

f32 = np.float32

# enum trajectory_state
TRAJECTORY_STATE_IDLE = 0
TRAJECTORY_STATE_FLYING = 1
TRAJECTORY_STATE_LANDING = 3
TRAJECTORY_STATE_DISABLED = 4


class Planner:
    """struct planner with its on-board trajectory. `fw2026` selects the 2026.08 planner."""

    __slots__ = ("state", "trajectory", "planned_trajectory", "fw2026")

    def __init__(self, fw2026: bool) -> None:
        self.fw2026 = fw2026
        self.state = TRAJECTORY_STATE_IDLE  # plan_init
        self.trajectory: PiecewiseTraj | None = None  # NULL until the first plan
        self.planned_trajectory = PiecewiseTraj()

    def copy(self) -> Planner:
        p = Planner(self.fw2026)
        p.state = self.state
        p.planned_trajectory = self.planned_trajectory.copy()
        p.trajectory = p.planned_trajectory if self.trajectory is not None else None
        return p

    # -- queries ----------------------------------------------------------------------------------------

    def plan_is_finished(self, t) -> bool:
        """(t - t_begin) >= duration * timescale. Before any plan 2026.08 returns true; 2023.11 dereferences
        NULL there (the twin raises)."""
        traj = self.trajectory
        if traj is None:
            if self.fw2026:
                return True
            raise RuntimeError("plan_is_finished before any plan: the 2023.11 firmware dereferences NULL")
        total = ZERO
        for piece in traj.pieces:
            total = total + piece.duration
        return bool((t - traj.t_begin) >= total * traj.timescale)

    def plan_is_stopped(self) -> bool:
        return self.state == TRAJECTORY_STATE_IDLE

    def plan_is_disabled(self) -> bool:
        return self.state == TRAJECTORY_STATE_DISABLED

    def plan_current_goal(self, t) -> TrajEval:
        """Evaluates FLYING and LANDING trajectories; a finished landing switches to IDLE first (and is
        still evaluated). Other states give the invalid evaluation."""
        if self.state == TRAJECTORY_STATE_LANDING and self.plan_is_finished(t):
            self.state = TRAJECTORY_STATE_IDLE
            return piecewise_eval(self.trajectory, t, self.fw2026)
        if self.state in (TRAJECTORY_STATE_LANDING, TRAJECTORY_STATE_FLYING):
            return piecewise_eval(self.trajectory, t, self.fw2026)
        return traj_eval_invalid()

    # -- commands ---------------------------------------------------------------------------------------

    def plan_stop(self) -> None:
        self.state = TRAJECTORY_STATE_IDLE

    def plan_disable(self) -> None:
        self.state = TRAJECTORY_STATE_DISABLED

    def _start(self, state: int, t) -> int:
        self.state = state
        self.planned_trajectory.t_begin = t
        self.trajectory = self.planned_trajectory
        return 0

    def _takeoff_or_landing(self, curr_pos, curr_yaw, hover_height, hover_yaw, duration) -> None:
        hover_pos = (curr_pos[0], curr_pos[1], hover_height)
        hover_yaw = normalize_radians(hover_yaw)
        curr_yaw = normalize_radians(curr_yaw)
        goal_yaw = curr_yaw + shortest_signed_angle_radians(curr_yaw, hover_yaw)
        piecewise_plan_7th_order_no_jerk(
            self.planned_trajectory, duration,
            curr_pos, curr_yaw, VZERO, ZERO, VZERO,
            hover_pos, goal_yaw, VZERO, ZERO, VZERO,
        )  # fmt: skip

    def plan_takeoff(self, curr_pos, curr_yaw, hover_height, hover_yaw, duration, t) -> int:
        """Rejected (1) unless IDLE."""
        if self.state != TRAJECTORY_STATE_IDLE:
            return 1
        self._takeoff_or_landing(curr_pos, curr_yaw, hover_height, hover_yaw, duration)
        return self._start(TRAJECTORY_STATE_FLYING, t)

    def plan_land(self, curr_pos, curr_yaw, hover_height, hover_yaw, duration, t) -> int:
        """Rejected (1) only while already LANDING."""
        if self.state == TRAJECTORY_STATE_LANDING:
            return 1
        self._takeoff_or_landing(curr_pos, curr_yaw, hover_height, hover_yaw, duration)
        return self._start(TRAJECTORY_STATE_LANDING, t)

    def plan_go_to_from(
        self, curr: TrajEval, relative: bool, linear: bool, hover_pos, hover_yaw, duration, t
    ) -> int:
        """Always accepted; FLYING afterwards. `linear` (2026.08 GO_TO_2) plans constant velocity ends."""
        if relative:
            hover_pos = vadd(hover_pos, curr.pos)
            hover_yaw = hover_yaw + curr.yaw
        curr_yaw = normalize_radians(curr.yaw)
        hover_yaw = normalize_radians(hover_yaw)
        delta_yaw = shortest_signed_angle_radians(curr_yaw, hover_yaw)
        goal_yaw = curr_yaw + delta_yaw
        if linear:
            vel = vdiv(vsub(hover_pos, curr.pos), duration)
            omz = delta_yaw / duration
            piecewise_plan_7th_order_no_jerk(
                self.planned_trajectory, duration,
                curr.pos, curr_yaw, vel, omz, VZERO,
                hover_pos, goal_yaw, vel, omz, VZERO,
            )  # fmt: skip
        else:
            piecewise_plan_7th_order_no_jerk(
                self.planned_trajectory, duration,
                curr.pos, curr_yaw, curr.vel, curr.omega[2], curr.acc,
                hover_pos, goal_yaw, VZERO, ZERO, VZERO,
            )  # fmt: skip
        return self._start(TRAJECTORY_STATE_FLYING, t)

    def plan_go_to(self, relative: bool, linear: bool, hover_pos, hover_yaw, duration, t) -> int:
        """From the current goal (position, velocity, acceleration, yaw, yaw rate)."""
        current = self.plan_current_goal(t)
        return self.plan_go_to_from(current, relative, linear, hover_pos, hover_yaw, duration, t)

    def plan_spiral_from(
        self,
        curr: TrajEval,
        sideways: bool,
        clockwise: bool,
        spiral_angle,
        radius0,
        radius_f,
        ascent,
        duration,
        t,
    ) -> int:
        """2026.08: an arc of spiral_angle (clamped to +-2 pi) from radius0 to radius_f rising by ascent."""
        two_pi = f32(2) * M_PI_F  # 2*PI with PI the float constant of arm_math.h
        if spiral_angle > two_pi:
            spiral_angle = two_pi
        elif spiral_angle < -two_pi:
            spiral_angle = -two_pi
        if radius0 < ZERO:
            radius0 = ZERO
        if radius_f < ZERO:
            radius_f = ZERO
        sense = f32(-1 + 2 * int(bool(clockwise)))  # int in C; it meets floats only in products
        one2 = f32(2)
        omz = -sense * spiral_angle / duration
        dz = ascent / duration
        dr = (radius_f - radius0) / duration
        pos0 = curr.pos
        phi0 = normalize_radians(curr.yaw)
        yaw_f = phi0 - sense * spiral_angle
        phi_f = phi0 - sense * spiral_angle
        c0, s0 = f32(cosf(phi0)), f32(sinf(phi0))
        c_f, s_f = f32(cosf(phi_f)), f32(sinf(phi_f))
        z0 = pos0[2]
        if sideways:
            x_c = pos0[0] + sense * radius0 * c0
            y_c = pos0[1] + sense * radius0 * s0
            dx0 = sense * (radius0 * s0 * omz - dr * c0)
            ddx0 = sense * (radius0 * c0 * omz * omz + one2 * dr * s0 * omz)
            x_f = -sense * radius_f * c_f
            dx_f = sense * (radius_f * s_f * omz - dr * c_f)
            ddx_f = sense * (radius_f * c_f * omz * omz + one2 * dr * s_f * omz)
            dy0 = sense * (-radius0 * c0 * omz - dr * s0)
            ddy0 = sense * (radius0 * s0 * omz * omz - one2 * dr * c0 * omz)
            y_f = -sense * radius_f * s_f
            dy_f = sense * (-radius_f * c_f * omz - dr * s_f)
            ddy_f = sense * (radius_f * s_f * omz * omz - one2 * dr * c_f * omz)
        else:
            x_c = pos0[0] + sense * radius0 * s0
            y_c = pos0[1] - sense * radius0 * c0
            dx0 = -sense * (radius0 * c0 * omz + dr * s0)
            ddx0 = sense * (radius0 * s0 * omz * omz - one2 * dr * c0 * omz)
            x_f = -sense * radius_f * s_f
            dx_f = -sense * (radius_f * c_f * omz + dr * s_f)
            ddx_f = sense * (radius_f * s_f * omz * omz - one2 * dr * c_f * omz)
            dy0 = sense * (-radius0 * s0 * omz + dr * c0)
            ddy0 = sense * (-radius0 * c0 * omz * omz - one2 * dr * s0 * omz)
            y_f = sense * radius_f * c_f
            dy_f = sense * (-radius_f * s_f * omz + dr * c_f)
            ddy_f = sense * (-radius_f * c_f * omz * omz - one2 * dr * s_f * omz)
        pos_f = (x_c + x_f, y_c + y_f, z0 + ascent)
        piecewise_plan_7th_order_no_jerk(
            self.planned_trajectory, duration,
            pos0, phi0, (dx0, dy0, dz), omz, (ddx0, ddy0, ZERO),
            pos_f, yaw_f, (dx_f, dy_f, dz), omz, (ddx_f, ddy_f, ZERO),
        )  # fmt: skip
        return self._start(TRAJECTORY_STATE_FLYING, t)
