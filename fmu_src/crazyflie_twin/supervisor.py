"""The supervisor (src/modules/src/supervisor.c): arming, is-flying and tumble checks, the commander watchdog,
and what each state does to the setpoint and the motors, for 2023.11 and 2026.08.

Runs at 25 Hz (RATE_SUPERVISOR) inside the stabilizer loop; times are FreeRTOS ticks (ms). The releases'
default configuration (CONFIG_MOTORS_REQUIRE_ARMING off) arms automatically once the pre-flight checks pass;
`auto_arming=False` models a build that requires the arming request (platform port). The watchdog: a
setpoint older than 500 ms while flying levels the vehicle out (roll = pitch = 0, yaw rate 0, z kept), older
than 2000 ms stops the motors and locks the supervisor (a reboot is needed). docs/FIRMWARE.md §17.7.
"""

from __future__ import annotations

import numpy as np

from . import supervisor_state_machine as sm
from .commander_types import FullSetpoint
from .stabilizer_types import MODE_ABS, MODE_DISABLE, MODE_VELOCITY

f32 = np.float32
RATE_SUPERVISOR = 25
RATE_MAIN_LOOP = 1000
COMMANDER_WDT_TIMEOUT_STABILIZE = 500
COMMANDER_WDT_TIMEOUT_SHUTDOWN = 2000
IS_FLYING_HYSTERESIS_THRESHOLD = 2000
EMERGENCY_STOP_WATCHDOG_TIMEOUT = 1000
TILT_ACC_Z = f32(0.5)  # 60 degrees of tilt when stationary
TILT_TIME = 1000
UPSIDE_DOWN_ACC_Z = f32(-0.2)
UPSIDE_DOWN_TIME = 100
FREE_FALL = f32(0.1)
PREFLIGHT_TIMEOUT_MS = 30000  # 2026.08 platform defaults
LANDING_TIMEOUT_MS = 3000
ARMING_SPINUP_TIMEOUT_MS = 2000


class Supervisor:
    """One vehicle's supervisor. `state_name` is the firmware's state ("ReadyToFly", "Flying", ...),
    `state` its number in the release's supervisorState_t."""

    def __init__(self, release: str, auto_arming: bool = True) -> None:
        self.fw2026 = release != "2023.11"
        self.release = release
        self.auto_arming = auto_arming
        self._table = sm.TRANSITIONS_2026 if self.fw2026 else sm.TRANSITIONS_2023
        self._names = sm.STATES_2026 if self.fw2026 else sm.STATES_2023
        self.state_name = "NotInitialized"
        self.is_arming_activated = False
        self.deprecated_arm_param = 0  # 2023.11 system.arm
        self.param_emergency_stop = 0  # stabilizer.stop
        self.emergency_stop_requested = False  # localization / supervisor port request
        self.emergency_stop_watchdog_tick = 0
        self.initial_tumble_tick = 0
        self.latest_thrust_tick = 0
        self.latest_arming_tick = 0
        self.latest_landing_tick = 0
        self.arming_spinup_start_tick = 0
        self.is_crashed = False
        self.tumble_check_enabled = True
        self.crash_detection_gs = f32(0.0)
        self.acc_norm = f32(0.0)
        self.preflight_timeout_ms = PREFLIGHT_TIMEOUT_MS
        self.landing_timeout_ms = LANDING_TIMEOUT_MS
        self.spinup_timeout_ms = ARMING_SPINUP_TIMEOUT_MS
        self.idle_thrust = 0
        self.latest_conditions = 0
        self.can_fly_log = False  # sys.canfly
        self.is_flying = False  # sys.isFlying
        self.is_tumbled = False  # sys.isTumbled
        self.info_bitfield = 0  # supervisor.info

    # -- queries --------------------------------------------------------------------------------------------

    @property
    def state(self) -> int:
        return self._names.index(self.state_name)

    def can_fly(self) -> bool:
        """supervisorCanFly: 2026.08 computes it from the state; 2023.11 returns the value of the last
        update (motors allowed to run)."""
        if self.fw2026:
            self.can_fly_log = self.state_name in ("ReadyToFly", "Flying", "WarningLevelOut", "Landed")
        return self.can_fly_log

    def are_motors_allowed_to_run(self) -> bool:
        allowed = ("ReadyToFly", "Flying", "WarningLevelOut")
        if self.fw2026:
            allowed += ("Arming", "Landed")
        return self.state_name in allowed

    def can_arm(self) -> bool:
        return self.state_name == "PreFlChecksPassed"

    def is_armed(self) -> bool:
        return self.is_arming_activated or (not self.fw2026 and self.deprecated_arm_param != 0)

    def is_locked(self) -> bool:
        return self.state_name == "Locked"

    # -- requests -------------------------------------------------------------------------------------------

    def request_arming(self, do_arm: bool) -> bool:
        """supervisorRequestArming (the platform port's arm command): refused unless the pre-flight checks
        have passed."""
        if bool(do_arm) == self.is_arming_activated:
            return True
        if do_arm and not self.can_arm():
            return False
        self.is_arming_activated = bool(do_arm)
        return True

    def request_crash_recovery(self, do_recovery: bool) -> bool:
        """2026.08 supervisorRequestCrashRecovery."""
        if do_recovery and not self.is_crashed:
            return True
        if do_recovery and self.is_crashed and not self.is_tumbled:
            self.is_crashed = False
            return True
        if not do_recovery:
            self.is_crashed = True
            return True
        return False

    # -- the 25 Hz update -----------------------------------------------------------------------------------

    def _is_flying_check(self, motor_ratios, tick: int) -> bool:
        if any(int(r) > self.idle_thrust for r in motor_ratios):  # brushed motors: type factor 1
            self.latest_thrust_tick = tick
        return (
            self.latest_thrust_tick != 0 and (tick - self.latest_thrust_tick) < IS_FLYING_HYSTERESIS_THRESHOLD
        )

    def _is_tumbled_check(self, acc, tick: int) -> bool:
        ax, ay, az = (f32(a) for a in acc)
        if self.fw2026:
            self.acc_norm = np.sqrt(ax * ax + ay * ay + az * az)
            if self.crash_detection_gs > 0 and abs(self.acc_norm - f32(1.0)) > self.crash_detection_gs:
                return True
        if abs(az) < FREE_FALL and abs(ay) < FREE_FALL and abs(ax) < FREE_FALL:
            self.initial_tumble_tick = 0
        if az < TILT_ACC_Z:
            if self.initial_tumble_tick == 0:
                self.initial_tumble_tick = tick
            tumbling = tick - self.initial_tumble_tick
            if az < UPSIDE_DOWN_ACC_Z and tumbling > UPSIDE_DOWN_TIME:
                return True
            if tumbling > TILT_TIME:
                return True
        else:
            self.initial_tumble_tick = 0
        return False

    def _conditions(self, acc, setpoint_timestamp: int, motor_ratios, tick: int) -> int:
        c = 0
        if self.is_armed():
            c |= sm.CB_ARMED
        if self._is_flying_check(motor_ratios, tick):
            c |= sm.CB_IS_FLYING
        if self._is_tumbled_check(acc, tick) and (self.tumble_check_enabled or not self.fw2026):
            c |= sm.CB_IS_TUMBLED
        age = (tick - int(setpoint_timestamp)) & 0xFFFFFFFF  # uint32 arithmetic
        if age > COMMANDER_WDT_TIMEOUT_STABILIZE:
            c |= sm.CB_COMMANDER_WDT_WARNING
        if age > COMMANDER_WDT_TIMEOUT_SHUTDOWN:
            c |= sm.CB_COMMANDER_WDT_TIMEOUT
        wd = self.emergency_stop_watchdog_tick
        if wd > 0 and not tick < wd + EMERGENCY_STOP_WATCHDOG_TIMEOUT:
            c |= sm.CB_EMERGENCY_STOP
        if self.emergency_stop_requested or self.param_emergency_stop:
            c |= sm.CB_EMERGENCY_STOP
        if self.fw2026:
            if self.is_crashed:
                c |= sm.CB_CRASHED
            if self.state_name == "ReadyToFly" and tick - self.latest_arming_tick > self.preflight_timeout_ms:
                c |= sm.CB_PREFLIGHT_TIMEOUT
            if self.latest_landing_tick != 0 and tick - self.latest_landing_tick > self.landing_timeout_ms:
                c |= sm.CB_LANDING_TIMEOUT
            c |= sm.CB_RPM_AT_ARMING_VALID  # no DShot RPM feedback on the brushed CF2
            if self.state_name == "Arming" and self.arming_spinup_start_tick != 0:
                if tick - self.arming_spinup_start_tick > self.spinup_timeout_ms:
                    c |= sm.CB_SPINUP_TIMEOUT
        return c

    def _post_transition(self, previous: str, tick: int) -> None:
        new = self.state_name
        if self.fw2026:
            self.arming_spinup_start_tick = tick if new == "Arming" else 0
            if new == "ReadyToFly":
                self.latest_arming_tick = tick
            if new == "Landed":
                self.latest_landing_tick = tick
            if new == "Crashed":
                self.request_crash_recovery(False)
            keep = ("Arming", "ReadyToFly", "Flying", "WarningLevelOut", "Landed")
        else:
            keep = ("ReadyToFly", "Flying", "WarningLevelOut")
        if new not in keep:
            self.request_arming(False)
        auto = self.auto_arming or (not self.fw2026 and self.deprecated_arm_param != 0)
        if auto and new == "PreFlChecksPassed":
            self.request_arming(True)

    def update(
        self, acc, setpoint: FullSetpoint, motor_ratios, step: int, tick: int, hl_state: int = 0,
        hl_finished: bool = False,
    ) -> None:  # fmt: skip
        """supervisorUpdate: acc in g (body frame), the setpoint the commander handed out (its timestamp
        is the watchdog's), the motor ratios of the last tick, the stabilizer step and tick (ms); the
        high-level planner's state and whether its trajectory is finished feed 2026.08's info bits."""
        if step % (RATE_MAIN_LOOP // RATE_SUPERVISOR) != 0:
            return
        conditions = self._conditions(acc, setpoint.timestamp, motor_ratios, tick)
        new = sm.state_update(self._table, self.state_name, conditions)
        if new != self.state_name:
            previous = self.state_name
            self.state_name = new
            self._post_transition(previous, tick)
        self.latest_conditions = conditions
        self._update_log(conditions, hl_state, hl_finished)

    def _update_log(self, conditions: int, hl_state: int, hl_finished: bool = False) -> None:
        self.can_fly_log = self.can_fly() if self.fw2026 else self.are_motors_allowed_to_run()
        self.is_flying = self.state_name in ("Flying", "WarningLevelOut")
        self.is_tumbled = (conditions & sm.CB_IS_TUMBLED) != 0
        bits = 0
        auto = self.auto_arming or (not self.fw2026 and self.deprecated_arm_param != 0)
        for flag, value in (
            (self.can_arm(), 0x0001), (self.is_armed(), 0x0002), (auto, 0x0004), (self.can_fly_log, 0x0008),
            (self.is_flying, 0x0010), (self.is_tumbled, 0x0020), (self.is_locked(), 0x0040),
        ):  # fmt: skip
            if flag:
                bits |= value
        if self.fw2026:
            if self.is_crashed:
                bits |= 0x0080
            if hl_state & 1:  # TRAJECTORY_STATE_FLYING bit: flying or landing
                bits |= 0x0100
            if hl_finished:
                bits |= 0x0200
            if hl_state == 4:
                bits |= 0x0400
        self.info_bitfield = bits

    def passes_setpoint(self) -> bool:
        """True in the states whose override leaves the setpoint as it is."""
        name = self.state_name
        return name in ("ReadyToFly", "Flying") or (self.fw2026 and name in ("Arming", "Landed"))

    def override_setpoint(self, sp: FullSetpoint) -> None:
        """supervisorOverrideSetpoint: unchanged while able to fly, levelled out in WarningLevelOut, the
        null setpoint in every other state."""
        if self.passes_setpoint():
            return
        if self.state_name == "WarningLevelOut":
            sp.mode = sp.mode._replace(
                x=MODE_DISABLE, y=MODE_DISABLE, roll=MODE_ABS, pitch=MODE_ABS, yaw=MODE_VELOCITY
            )
            zero = type(sp.thrust)(0.0)
            sp.attitude.roll = sp.attitude.pitch = zero
            sp.attitude_rate.yaw = zero
            return
        null = FullSetpoint(type(sp.thrust))
        for field in FullSetpoint.__slots__:
            setattr(sp, field, getattr(null, field))
