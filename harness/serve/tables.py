"""The parameter and log tables of a served vehicle, in the TOC's terms: type codes, flags and where each
value lives.

Names, C types and the keys into the twin are crazyflie_twin.firmware_names' (the one home of the release's
PARAM_ADD / LOG_ADD names). Added here, for the CRTP TOC: each parameter's flags (PARAM_ADD_CORE,
PARAM_PERSISTENT; read from the same firmware lines, identical in 2023.11 and 2026.08), the read-only
`deck.bc*` flags of the usual decks (all 0: no deck is modelled; the Crazyflie client reads them), the
estimator's quaternion `stateEstimate.qx..qw` (from the plant: the twin flies on the true state), and what
the console says when a parameter the twin does not model is written.

Type codes are the ones the TOC carries (param.h, log.h): parameters 0x08 uint8, 0x09 uint16, 0x0A uint32,
0x00 int8, 0x01 int16, 0x02 int32, 0x06 float, with flags 0x10 extended (persistent), 0x20 core, 0x40 read
only; log variables 1 uint8, 2 uint16, 3 uint32, 4 int8, 5 int16, 6 int32, 7 float, 8 FP16.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from crazyflie_twin import firmware_names as names

PARAM_TYPES = {"uint8": 0x08, "uint16": 0x09, "uint32": 0x0A, "int8": 0x00, "int16": 0x01, "int32": 0x02,
               "float": 0x06}  # fmt: skip
PARAM_EXTENDED, PARAM_CORE, PARAM_RONLY = 0x10, 0x20, 0x40
LOG_TYPES = {"uint8": 1, "uint16": 2, "uint32": 3, "int8": 4, "int16": 5, "int32": 6, "float": 7, "FP16": 8}
STRUCT = {"uint8": "<B", "uint16": "<H", "uint32": "<I", "int8": "<b", "int16": "<h", "int32": "<i",
          "float": "<f", "FP16": "<e"}  # fmt: skip
LOG_STRUCT = {code: STRUCT[name] for name, code in LOG_TYPES.items()}
PARAM_STRUCT = {code: STRUCT[name] for name, code in PARAM_TYPES.items()}

G = 9.81  # the accelerometer's unit, g (the plant's gravity)


@dataclass(frozen=True)
class ParamEntry:
    group: str
    name: str
    ctype: str  # uint8, uint16, ..., float
    key: str  # firmware_names' key ("twin:...", "hl:...", "rpyt:...", "sup:...", "unmodelled"), or "deck"
    default: float
    persistent: bool = False
    core: bool = False
    readonly: bool = False
    note: str = ""  # for a stored, not modelled parameter: what the console says when it is written

    @property
    def full_name(self) -> str:
        return f"{self.group}.{self.name}"

    @property
    def stored(self) -> bool:
        """Kept by the server, not by the twin (unmodelled parameters and the deck flags)."""
        return self.key in ("unmodelled", "deck")

    @property
    def type_byte(self) -> int:
        flags = (PARAM_EXTENDED if self.persistent else 0) | (PARAM_CORE if self.core else 0)
        flags |= PARAM_RONLY if self.readonly else 0
        return PARAM_TYPES[self.ctype] | flags


@dataclass(frozen=True)
class LogEntry:
    group: str
    name: str
    ctype: str
    get: Callable[[Any], float]  # value from a Vehicle

    @property
    def full_name(self) -> str:
        return f"{self.group}.{self.name}"

    @property
    def type_code(self) -> int:
        return LOG_TYPES[self.ctype]


def _short(ctype: str) -> str:
    return ctype.removesuffix("_t")


# PARAM_PERSISTENT and PARAM_ADD_CORE in the firmware's declarations (the same in both releases)
_PERSISTENT_GROUPS = {"pid_attitude", "pid_rate", "posCtlPid", "velCtlPid", "cppm"}
_PERSISTENT = {"pm.lowVoltage", "pm.criticalLowVoltage", "powerDist.idleThrust", "supervisor.crashDetectGs",
               "supervisor.landedTimeout", "supervisor.prefltTimeout", "supervisor.spinupTimeout",
               "supervisor.tmblChckEn"}  # fmt: skip
_CORE_GROUPS = {"flightmode", "motorPowerSet", "hlCommander", "pm"}
_CORE = {"commander.enHighLevel", "kalman.resetEstimation", "powerDist.idleThrust", "stabilizer.controller",
         "stabilizer.estimator", "stabilizer.stop", "system.arm"}  # fmt: skip
_CORE_EXCEPT = {"flightmode.yawMode"}  # PARAM_ADD, not _CORE

_NO_ESTIMATOR = "the twin flies on the true state (no estimator): accepted, no effect"
_NOTES = {
    "stabilizer.estimator": _NO_ESTIMATOR,
    "kalman.resetEstimation": _NO_ESTIMATOR,
    "commander.enHighLevel": "the high-level commander is always available here: accepted",
    "motorPowerSet.enable": "direct motor power is not modelled: accepted, no effect",
}
_NOT_MODELLED = "not modelled by the twin: stored, no effect"

# deck drivers: PARAM_ADD_CORE(PARAM_UINT8 | PARAM_RONLY, bc<Deck>, &isInit), 0 when the deck is absent: every
# flag the release's deck drivers declare (src/deck/drivers). No deck is modelled, but clients read these
# (the Crazyflie client's tabs do when it connects; a missing one raises inside its callbacks and stalls
# cflib's parameter reads).
_DECKS_2023 = ("bcAI", "bcActiveMarker", "bcBigQuad", "bcBuzzer", "bcCPPM", "bcDWM1000", "bcFlapperDeck",
               "bcFlow", "bcFlow2", "bcGTGPS", "bcLedRing", "bcLhTester", "bcLighthouse4", "bcLoco",
               "bcMultiranger", "bcOA", "bcUSD", "bcZRanger", "bcZRanger2")  # fmt: skip
_NEW_IN_2026 = ("bcACS37800", "bcCam", "bcCamLink", "bcColorLedBot", "bcColorLedTop", "bcLoadcell", "bcServo")
_DECKS_2026 = tuple(sorted((*_DECKS_2023, *_NEW_IN_2026), key=str.lower))


def decks(release: str) -> tuple[str, ...]:
    return _DECKS_2023 if release == "2023.11" else _DECKS_2026


def param_table(release: str, stabilizer: Any) -> tuple[ParamEntry, ...]:
    """Every served parameter in TOC order: firmware_names' table for the release, then the deck flags.
    Defaults are the boot values (the twin's, firmware_names' for the unmodelled ones, and the values a
    freshly built stabilizer holds for the commander's and supervisor's)."""
    defaults = names.param_defaults(release)
    out = []
    for e in names.param_table(release):
        full = f"{e.group}.{e.name}"
        default = defaults.get((e.group, e.name))
        if default is None:
            default = names.read_param(stabilizer, e.key)
        out.append(
            ParamEntry(
                e.group,
                e.name,
                _short(e.ctype),
                e.key,
                default,
                persistent=e.group in _PERSISTENT_GROUPS or full in _PERSISTENT,
                core=(e.group in _CORE_GROUPS or full in _CORE) and full not in _CORE_EXCEPT,
                note=_NOTES.get(full, _NOT_MODELLED) if e.key == "unmodelled" else "",
            )  # fmt: skip
        )
    out += [ParamEntry("deck", d, "uint8", "deck", 0, core=True, readonly=True) for d in decks(release)]
    return tuple(out)


def log_table(release: str) -> tuple[LogEntry, ...]:
    """Every served log variable in TOC order: firmware_names' table, read from the twin, then the
    quaternion, from the plant."""
    read = names.read_log
    out = [
        LogEntry(e.group, e.name, _short(e.ctype), lambda v, k=e.key: read(v.controller, k))
        for e in names.log_table(release)
    ]
    out += [
        LogEntry("stateEstimate", f"q{a}", "float", lambda v, a=a: getattr(v.plant, f"q{a}")) for a in "xyzw"
    ]
    return tuple(out)


def toc_crc(entries: list[tuple[int, str, str]]) -> int:
    """The TOC's fingerprint, chained as paramLogicInit/logInit chain theirs: crc32 over (previous crc,
    type byte, name) for each group marker and each variable, so that any change of the table changes the CRC
    (clients cache TOCs by it)."""
    import zlib

    crc = 0
    group = None
    for type_byte, grp, name in entries:
        if grp != group:
            crc = zlib.crc32(struct.pack("<IB", crc, 0x81) + grp.encode())
            group = grp
        crc = zlib.crc32(struct.pack("<IB", crc, type_byte) + name.encode())
    return crc


def clamp_to_type(ctype: str, value: float) -> float | int:
    """A value as the C variable of that type holds it (integers wrap as a memcpy of their low bytes)."""
    if ctype in ("float", "FP16"):
        return float(value)
    if not math.isfinite(value):
        return 0
    size = struct.calcsize(STRUCT[ctype])
    raw = int(value) & ((1 << (8 * size)) - 1)
    if ctype.startswith("int") and raw >= 1 << (8 * size - 1):
        raw -= 1 << (8 * size)
    return raw
