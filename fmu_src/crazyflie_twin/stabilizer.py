"""The 1 kHz stabilizer tick (src/modules/src/stabilizer.c), from raw gyro, state, setpoint and battery
voltage to motor PWM.

One tick, docs/FIRMWARE.md §1 and §16: sensorsAcquire (the driver's gyro filter), the state estimate (here the
input state converted to firmware units, §16.1: degrees in double then rounded to float32, legacy pitch sign),
the commander's setpoint (absolute position mode, or the null setpoint when `sp_active` is false),
controllerPid, then controlMotors: powerDistribution, batteryCompensation (with the 2026.08 supply-voltage
low-pass), powerDistributionCap and the 16-bit ratios that `motor.m1..m4` log. Time: tick n runs at t = (n -
1) ms; do_step(t, h) runs the ticks with round(t/1 ms) <= n - 1 < round((t + h)/1 ms) (docs/ARCHITECTURE.md).

Releases are chosen by name ("2023.11", "2026.08", or "seed-simulink" for the paper's Simulink controller,
which is not the firmware; see profiles.py).
"""

from __future__ import annotations

import copy
import math

import numpy as np

from .commander import COMMANDER_PRIORITY_HIGHLEVEL, Commander
from .commander_types import FullSetpoint
from .controller_full_state import BRESCIANINI, FULL_STATE, PID, FullStateControllers, resolve_controller
from .controller_pid import (
    ATTITUDE_RATE,
    CONTROL_PITCH,
    CONTROL_ROLL,
    CONTROL_YAW,
    ControllerPid,
    rate_do_execute,
)
from .motors import make_compensation
from .params import PARAMETERS, check_parameters, parameter_defaults
from .pid import GAINS
from .platform_defaults import cf_mass
from .power_distribution_quadrotor import (
    LegacyMixer,
    power_distribution_cap,
    power_distribution_seed,
    trunc_int32,
)
from .profiles import DEFAULT_PROPELLERS, DEFAULT_RELEASE, check_propellers, get_profile
from .sensors import GyroFilter
from .stabilizer_types import (
    MODES_NULL,
    MODES_POSITION,
    SP_X,
    SP_Y,
    SP_YAW,
    SP_Z,
    ST_PITCH,
    ST_ROLL,
    ST_VX,
    ST_VY,
    ST_VZ,
    ST_X,
    ST_Y,
    ST_YAW,
    ST_Z,
    Control,
    SensorData,
    Setpoint,
    State,
)  # fmt: skip
from .supervisor import Supervisor

RAD2DEG = 180.0 / math.pi
TICK = 0.001
VBAT_LPF_START = 4.2
VBAT_LPF_GAIN = 0.01

INPUT_NAMES = (
    "sp_active", "x_sp", "y_sp", "z_sp", "yaw_sp", "x", "y", "z", "vx", "vy", "vz",
    "roll", "pitch", "yaw", "p", "q", "r", "vbat",
)  # fmt: skip
INPUT_START = {"sp_active": True, "z_sp": 0.5, "vbat": 3.7}  # pmInit starts the measured voltage at 3.7 V

_COMMANDER_ATTRS = ("commander", "supervisor", "_hl_setpoint", "acc_x", "acc_y", "acc_z")
_STATE_ATTRS = (
    "_controller", "_gyro_filter", "_control", "_setpoint", "_state", "_sensors", "_mixer",
    "_step", "_next_index", "_sp_mode_active", "_vbat_filtered", "_vbat_used", "_u", "_bc", "_m", "_pwm",
    "_capped", "_full", "_controller_type", "_active",
)  # fmt: skip
CONTROLLER_PARAM = "stabilizer.controller"


class Stabilizer:
    """The controller twin. Set the input attributes (SI units), call tick() or do_step(), read the
    outputs."""

    def __init__(
        self,
        release: str = DEFAULT_RELEASE,
        propellers: str = DEFAULT_PROPELLERS,
        params: dict[str, float] | None = None,
        controller: int | str | None = None,
    ) -> None:
        self.profile = get_profile(release)
        check_propellers(propellers)
        self.release = release
        self.propellers = propellers
        values = parameter_defaults(release)
        if release == "2026.08":  # CF_MASS follows the propeller set (the thrust upgrade kit is heavier)
            values["ctrlMel.mass"] = cf_mass(release, propellers)
        if params:
            check_parameters(params)
            values.update({k: float(v) for k, v in params.items()})
        self._params = values
        # stabilizer.controller: the number the firmware runs (0, auto, reads back as 1, the PID)
        self._initial_controller = resolve_controller(release, controller)
        for name in INPUT_NAMES:
            setattr(self, name, INPUT_START.get(name, 0.0))
        # The commander path (docs/FIRMWARE.md §17.9): off by default, so the FMU's position-mode inputs
        # drive the controller. The accelerometer (g, body frame) only feeds the supervisor's tumble check.
        self.use_commander = False
        self.acc_x, self.acc_y, self.acc_z = 0.0, 0.0, 1.0
        self.reset()

    # -- configuration --------------------------------------------------------------------------------------

    @property
    def params(self) -> dict[str, float]:
        return dict(self._params)

    @property
    def controller(self) -> int:
        """stabilizer.controller as the firmware reads it back (the number of the running controller once a
        tick has run; 0 selects the PID and reads 1)."""
        return self._controller_type

    def set_param(self, name: str, value: float) -> None:
        """Change one firmware parameter at run time, as the Crazyflie client would. stabilizer.controller
        takes effect at the start of the next tick (controllerInit), as stabilizerTask checks it."""
        if name == CONTROLLER_PARAM:
            self._controller_type = resolve_controller(self.release, value)
            return
        check_parameters({name: value})
        self._params[name] = float(value)
        if self._full.set_gain(name, value):
            return
        group, field = name.split(".")
        ctl = self._controller
        if group in ("pid_attitude", "pid_rate"):
            axis, gain = field.split("_")
            pid = ctl.pid(f"pid_{axis}" + ("_rate" if group == "pid_rate" else ""))
            pid[GAINS[gain]] = value
        elif group in ("posCtlPid", "velCtlPid") and field[-2:] in ("Kp", "Ki", "Kd", "ff", "FF"):
            axis, gain = (
                (field[:-3], field[-3:]) if field.endswith(("Kff", "KFF")) else (field[:-2], field[-2:])
            )
            pid = ctl.pid(f"pid_{axis}")
            pid[GAINS[{"Kp": "kp", "Ki": "ki", "Kd": "kd", "Kff": "kff", "KFF": "kff"}[gain]]] = value
        else:
            ctl.set_limits(self._params)

    def reset(self) -> None:
        """Boot state: every memory zero, tick counter 1, the 2026.08 voltage filter at 4.2 V."""
        prof = self.profile
        num = prof.num
        zero = num(0.0)
        self._round = num(-0.0)  # firmware_inputs() rounds by adding it
        self._controller = ControllerPid(prof)
        self._controller.controller_pid_init(self._params)
        self._gyro_filter = GyroFilter(prof.gyro_filter, num)
        self._control = Control(zero)
        self._setpoint = Setpoint(zero)
        self._state = State(zero)
        self._sensors = SensorData(zero)
        self._mixer = LegacyMixer()
        self._compensation = make_compensation(prof.battery_law, self.propellers)
        self._vbat_filtered = num(VBAT_LPF_START)
        self._vbat_used = zero
        self._vbat_gain = num(VBAT_LPF_GAIN)
        self._step = 1
        self._sp_mode_active = None  # the sp_active whose modes the controller's spm holds
        self._next_index = None
        self._u = [0, 0, 0, 0]
        self._bc = [0, 0, 0, 0]
        self._m = [0, 0, 0, 0]
        self._pwm = [0.0, 0.0, 0.0, 0.0]
        self._capped = False
        firmware = prof.name in ("2023.11", "2026.08")
        self.commander = Commander(self.release) if firmware else None
        self.supervisor = Supervisor(self.release) if firmware else None
        self._hl_setpoint = FullSetpoint(num)  # stabilizer.c's tempSetpoint
        # Mellinger and Brescianini (firmware releases only): their arrays exist from boot, as their statics
        self._full = FullStateControllers(self.release, self.propellers, self._params) if firmware else None
        self._controller_type = self._initial_controller
        self._active = PID  # stabilizerInit: controllerInit(AutoSelect); the first tick switches if asked

    # -- state ----------------------------------------------------------------------------------------------

    def get_state(self) -> dict:
        """A deep, picklable copy of every hidden state (and the inputs and parameters)."""
        state = {name: getattr(self, name) for name in _STATE_ATTRS}
        if self.use_commander:  # the FMU never sets it: its state format stays as it is
            state.update({name: getattr(self, name) for name in _COMMANDER_ATTRS})
            state["use_commander"] = True
        state["inputs"] = {name: getattr(self, name) for name in INPUT_NAMES}
        state["params"] = self._params
        state["release"] = self.release
        state["propellers"] = self.propellers
        return copy.deepcopy(state)

    def set_state(self, state: dict) -> None:
        if state.get("release") != self.release or state.get("propellers") != self.propellers:
            raise ValueError(
                f"state of release {state.get('release')!r} / propellers {state.get('propellers')!r} "
                f"cannot be restored into a {self.release!r} / {self.propellers!r} stabilizer"
            )
        state = copy.deepcopy(state)
        for name in _STATE_ATTRS:
            setattr(self, name, state[name])
        for name in _COMMANDER_ATTRS:
            if name in state:
                setattr(self, name, state[name])
        self.use_commander = state.get("use_commander", False)
        for name, value in state["inputs"].items():
            setattr(self, name, value)
        self._params = state["params"]

    # -- stepping -------------------------------------------------------------------------------------------

    def do_step(self, t: float, h: float) -> int:
        """Run the ticks of [t, t + h) (docs/ARCHITECTURE.md rule); returns how many ran.

        Communication points are rounded to whole milliseconds. When a step starts where the previous one
        ended, to within one tick, it starts exactly there, so that each tick runs once even when t and the
        previous t + h round differently (points on half milliseconds)."""
        start = round(t / TICK)
        end = round((t + h) / TICK)
        if self._next_index is not None and abs(start - self._next_index) <= 1:
            start = self._next_index
        n = max(end - start, 0)
        for _ in range(n):
            self.tick()
        self._next_index = max(end, start)
        return n

    def _switch_controller(self) -> None:
        """stabilizerTask's `controllerGetType() != controllerType` check: controllerInit of the new one."""
        number = self._controller_type
        if number == PID:
            self._controller.controller_pid_init(self._params)
            # control_t is one struct: the PID's first odd tick keeps the legacy members it finds there
            ci, control = self._controller.ci, self._control
            ci[CONTROL_ROLL], ci[CONTROL_PITCH], ci[CONTROL_YAW] = control.roll, control.pitch, control.yaw
        else:
            self._full.init(number)
        self._active = number

    def tick(self) -> None:
        """One 1 kHz stabilizer pass with the current inputs."""
        if self._controller_type != self._active:
            self._switch_controller()
        step = self._step
        sensors = self._sensors
        state = self._state
        setpoint = self._setpoint

        gx, gy, gz, roll, pitch, yaw, x, y, z, vx, vy, vz, vbat, xs, ys, zs, yaws = self.firmware_inputs()

        # sensorsAcquire: raw gyro in deg/s (y not negated), then the driver's filter.
        self._gyro_filter.apply(sensors.gyro, gx, gy, gz)

        # stateEstimator: the input state in firmware units.
        att = state.attitude
        att.roll, att.pitch, att.yaw = roll, pitch, yaw
        pos = state.position
        pos.x, pos.y, pos.z = x, y, z
        vel = state.velocity
        vel.x, vel.y, vel.z = vx, vy, vz

        full = self._full if self._active in FULL_STATE else None
        if full is not None:
            gyro = sensors.gyro
            full.set_state(roll, pitch, yaw, x, y, z, vx, vy, vz)
            full.set_sensors(gyro.x, gyro.y, gyro.z, self._acc())

        if self.use_commander:
            self._tick_commander(step, sensors, state, vbat)
            return

        if full is not None:
            if self.sp_active:
                full.set_position_setpoint(MODES_POSITION, xs, ys, zs, yaws)
            else:
                full.set_position_setpoint(MODES_NULL, 0, 0, 0, 0)
            self._run_full(step)
            self._control_motors(vbat)
            self._step = step + 1
            return

        # commanderGetSetpoint: absolute position and yaw, or the null setpoint (every mode off, every field
        # 0).
        sp_pos = setpoint.position
        if self.sp_active:
            setpoint.mode = MODES_POSITION
            sp_pos.x, sp_pos.y, sp_pos.z = xs, ys, zs
            setpoint.attitude.yaw = yaws
        else:
            setpoint.mode = MODES_NULL
            zero = self._controller.zero
            sp_pos.x = sp_pos.y = sp_pos.z = zero
            setpoint.attitude.yaw = zero

        # the controller's own arrays, filled directly (ControllerPid.controller_pid packs the structs)
        ctl = self._controller
        st = ctl.st
        st[ST_ROLL], st[ST_PITCH], st[ST_YAW] = roll, pitch, yaw
        st[ST_X], st[ST_Y], st[ST_Z], st[ST_VX], st[ST_VY], st[ST_VZ] = x, y, z, vx, vy, vz
        sp = ctl.sp
        sp[SP_X], sp[SP_Y], sp[SP_Z], sp[SP_YAW] = sp_pos.x, sp_pos.y, sp_pos.z, setpoint.attitude.yaw
        if self.sp_active != self._sp_mode_active:
            ctl.spm[:7] = setpoint.mode
            self._sp_mode_active = self.sp_active
        gyro = sensors.gyro
        ctl.run(gyro.x, gyro.y, gyro.z, step)
        ctl.unpack_control(self._control)

        # controlMotors
        if self.profile.seed_motor_path:
            self._control_motors_seed(step)
        else:
            self._control_motors(vbat)
        self._step = step + 1

    def _tick_commander(self, step: int, sensors, state, vbat) -> None:
        """stabilizerTask's setpoint part (docs/FIRMWARE.md §17.9): the high-level commander on its 100 Hz
        steps into the commander at HIGHLEVEL priority, the commander's setpoint, the supervisor's 25 Hz
        update and override, the controller, and the motors only if the supervisor allows them."""
        cmd = self.commander
        sup = self.supervisor
        if cmd is None:
            raise ValueError(
                f"release {self.release!r} has no commander: use_commander needs a firmware release"
            )
        hl = cmd.high_level
        now_ms = step - 1  # tick n runs at (n - 1) ms
        fw2026 = sup.fw2026
        if fw2026:
            allowed = sup.can_fly()
        else:
            allowed = sup.are_motors_allowed_to_run()
        hl.block(not allowed)
        if (allowed or not fw2026) and hl.get_setpoint(self._hl_setpoint, state, step, now_us=now_ms * 1000):
            cmd.set_setpoint(self._hl_setpoint, COMMANDER_PRIORITY_HIGHLEVEL, now_ms)
        setpoint = cmd.peek_setpoint(state)  # not copied: nothing below changes it unless overridden
        if fw2026 and not allowed:
            setpoint = FullSetpoint(self.profile.num)  # fresh commander state, no flight setpoint
        acc = (self.acc_x, self.acc_y, self.acc_z)
        # 2026.08's 25 Hz update reads crtpCommanderHighLevelIsTrajectoryFinished for its info bits
        finished = fw2026 and step % 40 == 0 and hl.planner.plan_is_finished(hl._t(now_ms * 1000))
        sup.update(acc, setpoint, self._m, step, now_ms, hl.state, finished)
        if not sup.passes_setpoint():
            setpoint = setpoint.copy()
            sup.override_setpoint(setpoint)
        self._setpoint = setpoint
        rpyt = cmd.rpyt_decoder
        if rpyt.position_reset_requested:  # alt-hold's first packet resets the position PIDs and filters
            rpyt.position_reset_requested = False
            self._controller.reset_position_pids()
        if self._active in FULL_STATE:
            self._full.pack_setpoint(setpoint)
            self._run_full(step)
        else:
            self._controller.controller_pid(self._control, setpoint, sensors, state, step)
        self._sp_mode_active = None  # the struct path wrote other modes into the controller's arrays
        run = sup.are_motors_allowed_to_run() if fw2026 else allowed
        if run:
            self._control_motors(vbat)
        else:  # motorsStop
            for i in range(4):
                self._m[i] = 0
        # a command given before the next tick gets that tick's time (the planner vectors' convention:
        # events of tick k at k ms, then the setpoint)
        hl.now_us = (now_ms + 1) * 1000
        self._step = step + 1

    def firmware_inputs(self) -> tuple:
        """The 17 inputs as the firmware gets them (docs/FIRMWARE.md §16.1), each rounded once to the number
        type: raw gyro p, q, r and roll, pitch, yaw in degrees (computed in double, the legacy pitch as
        -(pitch * RAD2DEG)), position, velocity, vbat, the setpoint position and its yaw in degrees.

        The inputs are Python floats or ints (what the FMU adapter and the in-process loop set). Rounding is
        `r + value` with r the number type's -0.0: for np.float32, numpy turns the Python float into the
        nearest binary32 (ties to even, overflow to inf with numpy's overflow warning), exactly what
        `np.float32(value)` does, and adding -0.0 changes nothing, not even the sign of a zero (+0.0 would
        turn -0.0 into +0.0). That is 17 scalar additions, about 0.9 us a tick, against 1.8 us for filling
        and unpacking a float32 array and 3 us for 17 np.float32() calls. A numpy float64 input would not
        be rounded (float32 + float64 is float64): convert such values with float() before setting them."""
        r = self._round
        return (
            r + self.p * RAD2DEG, r + self.q * RAD2DEG, r + self.r * RAD2DEG,
            r + self.roll * RAD2DEG, r + -(self.pitch * RAD2DEG), r + self.yaw * RAD2DEG,
            r + self.x, r + self.y, r + self.z, r + self.vx, r + self.vy, r + self.vz, r + self.vbat,
            r + self.x_sp, r + self.y_sp, r + self.z_sp, r + self.yaw_sp * RAD2DEG,
        )  # fmt: skip

    def _battery_voltage(self, vbat):
        if self.profile.vbat_lpf:
            sv = self._vbat_filtered
            sv = sv + (self._vbat_gain * (vbat - sv))
            self._vbat_filtered = sv
            return sv
        return vbat

    def _acc(self) -> tuple:
        num = self.profile.num
        return num(self.acc_x), num(self.acc_y), num(self.acc_z)

    def _run_full(self, step: int) -> None:
        """Mellinger or Brescianini on the arrays; Mellinger's legacy members into control_t when written."""
        full = self._full
        with np.errstate(all="ignore"):  # NaN and inf follow IEEE rules, as in the firmware; no warnings
            wrote = full.run(self._active, step)
        if wrote:
            control = self._control
            control.roll, control.pitch, control.yaw, control.thrust = full.legacy()

    def _control_motors(self, vbat) -> None:
        u = self._u
        bc = self._bc
        if self._active == BRESCIANINI:  # controlModeForceTorque
            with np.errstate(all="ignore"):
                self._full.force_torque(u)
        else:
            self._mixer.power_distribution_legacy(self._control, u)
        v = self._battery_voltage(vbat)
        self._vbat_used = v
        comp = self._compensation.motors_compensate_battery_voltage
        b1, b2, b3, b4 = comp(u[0], v), comp(u[1], v), comp(u[2], v), comp(u[3], v)
        try:  # the (int32) conversion at the caller
            bc[0], bc[1], bc[2], bc[3] = int(b1), int(b2), int(b3), int(b4)
        except (ValueError, OverflowError):
            for i, value in enumerate((b1, b2, b3, b4)):
                bc[i] = trunc_int32(value)
        self._capped = power_distribution_cap(bc, self._m)

    def _control_motors_seed(self, step: int) -> None:
        # The seed's mixer runs at its 500 Hz hits and is held; the compensation follows the battery voltage.
        if rate_do_execute(ATTITUDE_RATE, step - self.profile.phase_offset):
            power_distribution_seed(self._control, self._u)
        v = float(self.vbat)
        self._vbat_used = v
        comp = self._compensation.motors_compensate_battery_voltage
        for i in range(4):
            pwm = comp(self._u[i], v)
            self._bc[i] = pwm
            self._pwm[i] = pwm
            self._m[i] = int(round(pwm))
        self._capped = False

    # -- outputs --------------------------------------------------------------------------------------------

    m1 = property(lambda self: self._m[0])
    m2 = property(lambda self: self._m[1])
    m3 = property(lambda self: self._m[2])
    m4 = property(lambda self: self._m[3])
    cmd_roll = property(lambda self: self._control.roll)
    cmd_pitch = property(lambda self: self._control.pitch)
    cmd_yaw = property(lambda self: self._control.yaw)
    cmd_thrust = property(lambda self: float(self._control.thrust))
    rate_sp_roll = property(lambda self: float(self._controller.rate_desired.roll))
    rate_sp_pitch = property(lambda self: float(self._controller.rate_desired.pitch))
    rate_sp_yaw = property(lambda self: float(self._controller.rate_desired.yaw))
    att_sp_roll = property(lambda self: float(self._controller.attitude_desired.roll))
    att_sp_pitch = property(lambda self: float(self._controller.attitude_desired.pitch))
    att_sp_yaw = property(lambda self: float(self._controller.attitude_desired.yaw))
    step = property(lambda self: self._step - 1, doc="the tick counter of the last tick (0 before the first)")
    actuator_thrust = property(lambda self: float(self._controller.actuator_thrust))
    log_cmd_thrust = property(lambda self: float(self._controller.cmd_thrust_log))
    u1 = property(lambda self: self._u[0])
    u2 = property(lambda self: self._u[1])
    u3 = property(lambda self: self._u[2])
    u4 = property(lambda self: self._u[3])
    bc1 = property(lambda self: self._bc[0])
    bc2 = property(lambda self: self._bc[1])
    bc3 = property(lambda self: self._bc[2])
    bc4 = property(lambda self: self._bc[3])
    capped = property(lambda self: int(self._capped))
    vbat_used = property(lambda self: float(self._vbat_used))
    duty1 = property(lambda self: self._m[0] >> 8)
    duty2 = property(lambda self: self._m[1] >> 8)
    duty3 = property(lambda self: self._m[2] >> 8)
    duty4 = property(lambda self: self._m[3] >> 8)
    gyro_x = property(lambda self: float(self._sensors.gyro.x))
    gyro_y = property(lambda self: float(self._sensors.gyro.y))
    gyro_z = property(lambda self: float(self._sensors.gyro.z))
    pwm1 = property(lambda self: self._pwm[0], doc="seed-simulink: the unquantised PWM (double)")
    pwm2 = property(lambda self: self._pwm[1])
    pwm3 = property(lambda self: self._pwm[2])
    pwm4 = property(lambda self: self._pwm[3])


__all__ = ["Stabilizer", "INPUT_NAMES", "PARAMETERS"]
