"""The firmware's parameter and log variable names with their C types, per release: the one home of the
names a Crazyflie client sees (the PARAM_ADD / LOG_ADD entries of the firmware files named below;
docs/FIRMWARE.md §17.10).

`param_table(release)` and `log_table(release)` list `Entry(group, name, ctype, key)`. `key` says where the
twin keeps the value: "twin:<name>" a parameter of params.py (Stabilizer.set_param), "hl:", "rpyt:" and
"sup:" an attribute of the high-level commander, the RPYT decoder or the supervisor; "ctl:controller" the
selected controller (stabilizer.controller, Stabilizer.controller); "unmodelled" a
parameter that exists on the Crazyflie but changes nothing in the twin (its default is in
`UNMODELLED_DEFAULTS`). Log keys are read with `read_log(stabilizer, key)`; params with `read_param` and
`write_param`. C types are the firmware's: float, uint8_t, int8_t, uint16_t, int16_t, uint32_t, int32_t.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .params import PARAMETERS, parameter_defaults


class Entry(NamedTuple):
    group: str
    name: str
    ctype: str
    key: str


F, U8, I8, U16, I16, U32, I32 = "float", "uint8_t", "int8_t", "uint16_t", "int16_t", "uint32_t", "int32_t"
RELEASES = ("2023.11", "2026.08")
CONTROLLER_KEY = "ctl:controller"  # stabilizer.controller: Stabilizer.controller / set_param


def _check(release: str) -> None:
    if release not in RELEASES:
        raise ValueError(f"no firmware name table for {release!r}; known releases: {', '.join(RELEASES)}")


# -- parameters ---------------------------------------------------------------------------------------------

_UNMODELLED_COMMON = [
    # stabilizer.c, estimator_kalman.c, commander.c, power_distribution_quadrotor.c, pm_stm32f4.c, motors.c
    ("stabilizer", "estimator", U8, 0),
    ("kalman", "resetEstimation", U8, 0),
    ("commander", "enHighLevel", U8, 0),
    ("powerDist", "idleThrust", U32, 0),
    ("pm", "lowVoltage", F, 3.2),
    ("pm", "criticalLowVoltage", F, 3.0),
    ("motorPowerSet", "enable", U8, 0),
    ("motorPowerSet", "m1", U16, 0),
    ("motorPowerSet", "m2", U16, 0),
    ("motorPowerSet", "m3", U16, 0),
    ("motorPowerSet", "m4", U16, 0),
    ("pid_attitude", "yawMaxDelta", F, 0.0),
    ("pid_attitude", "attFiltEn", I8, 0),
    ("pid_attitude", "attFiltCut", F, 15.0),
    ("cppm", "rateRoll", F, 720.0),
    ("cppm", "ratePitch", F, 720.0),
    ("cppm", "angPitch", F, 50.0),
    ("cppm", "angRoll", F, 50.0),
    ("cppm", "rateYaw", F, 400.0),
    ("supervisor", "infdmp", U8, 0),
]


def _modelled_params() -> list[Entry]:
    out = []
    for name, spec in PARAMETERS.items():
        group, field = name.split(".")
        out.append(Entry(group, field, U16 if spec.is_uint16 else F, f"twin:{name}"))
    return out


def param_table(release: str) -> list[Entry]:
    """Every parameter the twin answers to for the release, in TOC order (group by group)."""
    _check(release)
    fw2026 = release == "2026.08"
    rows = _modelled_params()
    rows += [
        Entry("hlCommander", "vtoff", F, "hl:default_takeoff_velocity"),
        Entry("hlCommander", "vland", F, "hl:default_landing_velocity"),
    ]
    if fw2026:
        rows.append(Entry("hlCommander", "groupmask", U8, "hl:group_mask"))
    rows += [
        Entry("flightmode", "althold", U8, "rpyt:alt_hold"),
        Entry("flightmode", "poshold", U8, "rpyt:pos_hold"),
        Entry("flightmode", "posSet", U8, "rpyt:pos_set"),
        Entry("flightmode", "yawMode", U8, "rpyt:yaw_mode"),
        Entry("flightmode", "stabModeRoll", U8, "rpyt:stab_mode_roll"),
        Entry("flightmode", "stabModePitch", U8, "rpyt:stab_mode_pitch"),
        Entry("flightmode", "stabModeYaw", U8, "rpyt:stab_mode_yaw"),
        Entry("stabilizer", "stop", U8, "sup:param_emergency_stop"),
        Entry("stabilizer", "controller", U8, CONTROLLER_KEY),
    ]
    if fw2026:
        rows += [
            Entry("supervisor", "prefltTimeout", U16, "sup:preflight_timeout_ms"),
            Entry("supervisor", "landedTimeout", U16, "sup:landing_timeout_ms"),
            Entry("supervisor", "tmblChckEn", U8, "sup:tumble_check_enabled"),
            Entry("supervisor", "spinupTimeout", U16, "sup:spinup_timeout_ms"),
            Entry("supervisor", "crashDetectGs", F, "sup:crash_detection_gs"),
        ]
    else:
        rows.append(Entry("system", "arm", I8, "sup:deprecated_arm_param"))
    rows += [Entry(g, n, t, "unmodelled") for g, n, t, _ in _UNMODELLED_COMMON]
    return _grouped(rows)


UNMODELLED_DEFAULTS: dict[tuple[str, str], float] = {(g, n): v for g, n, _, v in _UNMODELLED_COMMON}


def _grouped(rows: list[Entry]) -> list[Entry]:
    """Stable order with each group's entries together (the TOC lists group by group)."""
    order: dict[str, list[Entry]] = {}
    for row in rows:
        order.setdefault(row.group, []).append(row)
    return [row for group in order.values() for row in group]


def _target(stab, key: str):
    kind, attr = key.split(":", 1)
    cmd = stab.commander
    if cmd is None:
        raise ValueError(f"parameter {key!r} needs a firmware release (the {stab.release!r} twin has none)")
    return {"hl": cmd.high_level, "rpyt": cmd.rpyt_decoder, "sup": stab.supervisor}[kind], attr


def read_param(stab, key: str) -> float:
    """The current value of a parameter key (see the module docstring) of a Stabilizer."""
    if key.startswith("twin:"):
        return float(stab.params[key[5:]])
    if key == CONTROLLER_KEY:
        return float(stab.controller)
    obj, attr = _target(stab, key)
    return float(getattr(obj, attr))


def write_param(stab, key: str, value: float) -> None:
    """Set a parameter key; twin parameters go through Stabilizer.set_param (with its checks)."""
    if key.startswith("twin:"):
        stab.set_param(key[5:], value)
        return
    if key == CONTROLLER_KEY:  # a uint8: the selection's checks name what the twin runs
        stab.set_param("stabilizer.controller", int(value))
        return
    obj, attr = _target(stab, key)
    old = getattr(obj, attr)
    if isinstance(old, bool):
        setattr(obj, attr, bool(value))
    elif isinstance(old, int):
        setattr(obj, attr, int(value))
    else:
        setattr(obj, attr, type(old)(value))


def param_defaults(release: str) -> dict[tuple[str, str], float]:
    """Every parameter's boot value for the release."""
    twin = parameter_defaults(release)
    out = {}
    for e in param_table(release):
        if e.key.startswith("twin:"):
            out[(e.group, e.name)] = float(twin[e.key[5:]])
        elif e.key == CONTROLLER_KEY:
            out[(e.group, e.name)] = 1.0  # stabilizerInit runs controllerInit(AutoSelect): the PID, 1
        elif e.key == "unmodelled":
            out[(e.group, e.name)] = float(UNMODELLED_DEFAULTS[(e.group, e.name)])
    return out


# -- log variables ------------------------------------------------------------------------------------------


def log_table(release: str) -> list[Entry]:
    """The log variables the twin can produce for the release (stabilizer.c, controller_pid.c, motors.c,
    pm_stm32f4.c, supervisor.c), keys for read_log."""
    _check(release)
    fw2026 = release == "2026.08"
    rows = [Entry("stateEstimate", n, F, f"state.{n}") for n in ("x", "y", "z", "vx", "vy", "vz")]
    rows += [Entry("stateEstimate", n, F, f"state.{n}") for n in ("roll", "pitch", "yaw")]
    rows += [Entry("stabilizer", n, F, f"state.{n}") for n in ("roll", "pitch", "yaw")]
    rows.append(Entry("stabilizer", "thrust", F, "control.thrust"))
    rows += [
        Entry("ctrltarget", n, F, f"sp.{n}") for n in ("x", "y", "z", "vx", "vy", "vz", "ax", "ay", "az")
    ]
    rows += [Entry("ctrltarget", n, F, f"sp.{n}") for n in ("roll", "pitch", "yaw")]
    if fw2026:
        rows.append(Entry("ctrltarget", "thrust", F, "sp.thrust"))
        rows += [
            Entry("ctrltarget", f"mode_{m}", U8, f"sp.mode_{m}")
            for m in ("x", "y", "z", "roll", "pitch", "yaw", "quat")
        ]
    motor_t = U16 if fw2026 else U32
    rows += [Entry("motor", f"m{i}", motor_t, f"motor.m{i}") for i in range(1, 5)]
    rows += [Entry("motor", f"m{i}req", I32, f"motor.m{i}req") for i in range(1, 5)]
    rows += [Entry("gyro", a, F, f"gyro.{a}") for a in "xyz"]
    rows += [Entry("acc", a, F, f"acc.{a}") for a in "xyz"]
    rows += [
        Entry("pm", "vbat", F, "pm.vbat"),
        Entry("pm", "state", I8, "pm.state"),
        Entry("pm", "batteryLevel", U8, "pm.batteryLevel"),
    ]
    rows += [
        Entry("controller", "cmd_thrust", F, "ctl.cmd_thrust"),
        Entry("controller", "cmd_roll", F, "ctl.cmd_roll"),
        Entry("controller", "cmd_pitch", F, "ctl.cmd_pitch"),
        Entry("controller", "cmd_yaw", F, "ctl.cmd_yaw"),
        Entry("controller", "actuatorThrust", F, "ctl.actuatorThrust"),
        Entry("controller", "roll", F, "ctl.roll"),
        Entry("controller", "pitch", F, "ctl.pitch"),
        Entry("controller", "yaw", F, "ctl.yaw"),
        Entry("controller", "rollRate", F, "ctl.rollRate"),
        Entry("controller", "pitchRate", F, "ctl.pitchRate"),
        Entry("controller", "yawRate", F, "ctl.yawRate"),
        Entry("controller", "ctr_yaw", I16, "ctl.ctr_yaw"),
    ]
    rows += [
        Entry("sys", "canfly", U8, "sup.canfly"),
        Entry("sys", "isFlying", U8, "sup.isFlying"),
        Entry("sys", "isTumbled", U8, "sup.isTumbled"),
        Entry("supervisor", "info", U16, "sup.info"),
    ]
    if fw2026:
        rows.append(Entry("supervisor", "accNorm", F, "sup.accNorm"))
    return _grouped(rows)


LIPO_CHARGE_CURVE = (3.00, 3.78, 3.83, 3.87, 3.89, 3.92, 3.96, 4.00, 4.04, 4.10)  # pm_stm32f4.c, V
LOW_VOLTAGE = 3.2  # DEFAULT_BAT_LOW_VOLTAGE of the CF2


def _pm_state(stab) -> int:
    """pmState: battery (0), or lowPower (3) below pm.lowVoltage; the firmware waits 5 s below it first,
    the twin does not, and it has no USB charger states."""
    return 3 if float(stab.vbat) < LOW_VOLTAGE else 0


def _battery_level(stab) -> int:
    """pm.batteryLevel = 10 * pmBatteryChargeFromVoltage: the index of the first curve point at or above
    the voltage, 0 below 3.00 V, 90 above 4.10 V."""
    v = float(np.float32(stab.vbat))
    curve = [float(np.float32(c)) for c in LIPO_CHARGE_CURVE]
    if v < curve[0]:
        return 0
    if v > curve[9]:
        return 90
    charge = 0
    while v > curve[charge]:
        charge += 1
    return 10 * charge


_STATE = {
    "x": lambda s: s._state.position.x, "y": lambda s: s._state.position.y,
    "z": lambda s: s._state.position.z, "vx": lambda s: s._state.velocity.x,
    "vy": lambda s: s._state.velocity.y, "vz": lambda s: s._state.velocity.z,
    "roll": lambda s: s._state.attitude.roll, "pitch": lambda s: s._state.attitude.pitch,
    "yaw": lambda s: s._state.attitude.yaw,
}  # fmt: skip
_SP = {
    "x": lambda p: p.position.x, "y": lambda p: p.position.y, "z": lambda p: p.position.z,
    "vx": lambda p: p.velocity.x, "vy": lambda p: p.velocity.y, "vz": lambda p: p.velocity.z,
    "ax": lambda p: getattr(p, "acceleration", None) and p.acceleration.x,
    "ay": lambda p: getattr(p, "acceleration", None) and p.acceleration.y,
    "az": lambda p: getattr(p, "acceleration", None) and p.acceleration.z,
    "roll": lambda p: p.attitude.roll, "pitch": lambda p: p.attitude.pitch,
    "yaw": lambda p: p.attitude_rate.yaw,  # the firmware logs attitudeRate.yaw as ctrltarget.yaw
    "thrust": lambda p: p.thrust,
}  # fmt: skip
_MODE_INDEX = {m: i for i, m in enumerate(("x", "y", "z", "roll", "pitch", "yaw", "quat"))}


def read_log(stab, key: str) -> float:
    """The value of a log key of a Stabilizer, as a Python number (the serve side packs it by ctype)."""
    group, name = key.split(".", 1)
    if group == "state":
        return float(_STATE[name](stab))
    if group == "sp":
        sp = stab._setpoint
        if name.startswith("mode_"):
            return int(sp.mode[_MODE_INDEX[name[5:]]])
        value = _SP[name](sp)
        return float(value or 0.0)
    if group == "control":
        return float(stab._control.thrust)
    if group == "motor":
        i = int(name[1]) - 1
        return int(stab._m[i]) if not name.endswith("req") else int(stab._bc[i])
    if group == "gyro":
        return float(getattr(stab._sensors.gyro, name))
    if group == "acc":
        return float(getattr(stab, f"acc_{name}"))
    if group == "pm":
        if name == "vbat":
            return float(stab.vbat)
        return _pm_state(stab) if name == "state" else _battery_level(stab)
    if group == "ctl":
        return _read_controller(stab, name)
    if group == "sup":
        sup = stab.supervisor
        if sup is None:
            return 0
        return {
            "canfly": lambda: int(sup.can_fly_log),
            "isFlying": lambda: int(sup.is_flying),
            "isTumbled": lambda: int(sup.is_tumbled),
            "info": lambda: int(sup.info_bitfield),
            "accNorm": lambda: float(sup.acc_norm),
        }[name]()
    raise ValueError(f"unknown log key {key!r}")


def _read_controller(stab, name: str) -> float:
    ctl = stab._controller
    if name == "cmd_thrust":
        return float(ctl.cmd_thrust_log)
    if name in ("cmd_roll", "cmd_pitch", "cmd_yaw"):
        # controller_pid.c logs the int16 outputs as floats, cmd_yaw after control.yaw's negation
        c = stab._control
        return float({"cmd_roll": c.roll, "cmd_pitch": c.pitch, "cmd_yaw": c.yaw}[name])
    if name == "actuatorThrust":
        return float(ctl.actuator_thrust)
    if name in ("roll", "pitch", "yaw"):
        return float(getattr(ctl.attitude_desired, name))
    if name in ("rollRate", "pitchRate", "yawRate"):
        return float(getattr(ctl.rate_desired, name[:-4]))
    if name == "ctr_yaw":
        return int(stab._control.yaw)
    raise ValueError(f"unknown controller log {name!r}")
