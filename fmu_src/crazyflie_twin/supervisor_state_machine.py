"""The supervisor's state machine (src/modules/src/supervisor_state_machine.c), per release.

Each state has an ordered list of transitions (new state, triggers, negated triggers, trigger combiner,
blockers, negated blockers, blocker combiner); the first whose triggers match and whose blockers do not is
taken. docs/FIRMWARE.md §17.7 lists the tables.
"""

from __future__ import annotations

# condition bits (supervisorConditions_t; 2023.11 has the first six)
CB_NONE = 0
CB_ARMED = 1 << 0
CB_IS_FLYING = 1 << 1
CB_IS_TUMBLED = 1 << 2
CB_COMMANDER_WDT_WARNING = 1 << 3
CB_COMMANDER_WDT_TIMEOUT = 1 << 4
CB_EMERGENCY_STOP = 1 << 5
CB_CRASHED = 1 << 6  # 2026.08 from here on
CB_PREFLIGHT_TIMEOUT = 1 << 7
CB_LANDING_TIMEOUT = 1 << 8
CB_DECK_FAULT = 1 << 9
CB_RPM_AT_ARMING_VALID = 1 << 10
CB_SPINUP_TIMEOUT = 1 << 11
CB_MOTORS_NOT_RESPONDING = 1 << 12

ALL, ANY, ALWAYS, NEVER = 0, 1, 2, 3

# supervisorState_t of each release, by name -> number
STATES_2023 = (
    "NotInitialized", "PreFlChecksNotPassed", "PreFlChecksPassed", "ReadyToFly", "Flying", "Landed",
    "Reset", "WarningLevelOut", "ExceptFreeFall", "Locked",
)  # fmt: skip
STATES_2026 = (
    "NotInitialized", "PreFlChecksNotPassed", "PreFlChecksPassed", "Arming", "ReadyToFly", "Flying",
    "Landed", "Reset", "WarningLevelOut", "ExceptFreeFall", "Locked", "Crashed",
)  # fmt: skip


def _t(new, trig=CB_NONE, neg=CB_NONE, comb=ALL, block=CB_NONE, neg_block=CB_NONE, block_comb=NEVER):
    return (new, trig, neg, comb, block, neg_block, block_comb)


_TUMBLE = CB_IS_TUMBLED  # SUPERVISOR_TUMBLE_CHECK_ENABLE is true on the CF2

TRANSITIONS_2023 = {
    "NotInitialized": [_t("PreFlChecksNotPassed", comb=ALWAYS)],
    "PreFlChecksNotPassed": [
        _t("ExceptFreeFall", CB_EMERGENCY_STOP, comb=ANY),
        _t("PreFlChecksPassed", comb=ALWAYS, block=_TUMBLE, block_comb=ANY),
    ],
    "PreFlChecksPassed": [
        _t("ExceptFreeFall", CB_EMERGENCY_STOP, comb=ANY),
        _t("PreFlChecksNotPassed", _TUMBLE, comb=ANY),
        _t("ReadyToFly", CB_ARMED, comb=ALL, block=_TUMBLE, block_comb=ANY),
    ],
    "ReadyToFly": [
        _t("ExceptFreeFall", CB_EMERGENCY_STOP, comb=ANY),
        _t("PreFlChecksNotPassed", _TUMBLE, CB_ARMED, comb=ANY),
        _t("Flying", CB_IS_FLYING, comb=ALL),
    ],
    "Flying": [
        _t("ExceptFreeFall", CB_COMMANDER_WDT_TIMEOUT | _TUMBLE | CB_EMERGENCY_STOP, CB_ARMED, comb=ANY),
        _t("WarningLevelOut", CB_COMMANDER_WDT_WARNING, comb=ALL),
        _t("Landed", CB_NONE, CB_IS_FLYING, comb=ALL),
    ],
    "Landed": [_t("Reset", comb=ALWAYS)],
    "Reset": [_t("PreFlChecksNotPassed", comb=ALWAYS)],
    "WarningLevelOut": [
        _t("ExceptFreeFall", CB_COMMANDER_WDT_TIMEOUT | _TUMBLE | CB_EMERGENCY_STOP, CB_ARMED, comb=ANY),
        _t("Flying", CB_NONE, CB_COMMANDER_WDT_WARNING | CB_COMMANDER_WDT_TIMEOUT, comb=ALL),
    ],
    "ExceptFreeFall": [_t("Locked", comb=ALWAYS)],
    "Locked": [_t("Locked", comb=NEVER, block_comb=ALWAYS)],
}

TRANSITIONS_2026 = {
    "NotInitialized": [_t("PreFlChecksNotPassed", comb=ALWAYS)],
    "PreFlChecksNotPassed": [
        _t("ExceptFreeFall", CB_EMERGENCY_STOP, comb=ANY),
        _t("PreFlChecksPassed", comb=ALWAYS, block=CB_IS_TUMBLED | CB_DECK_FAULT, block_comb=ANY),
    ],
    "PreFlChecksPassed": [
        _t("ExceptFreeFall", CB_EMERGENCY_STOP, comb=ANY),
        _t("PreFlChecksNotPassed", CB_IS_TUMBLED | CB_DECK_FAULT, comb=ANY),
        _t("Arming", CB_ARMED, comb=ALL, block=CB_IS_TUMBLED, block_comb=ANY),
    ],
    "Arming": [
        _t("ExceptFreeFall", CB_EMERGENCY_STOP, comb=ANY),
        _t("PreFlChecksNotPassed", CB_IS_TUMBLED | CB_SPINUP_TIMEOUT, CB_ARMED, comb=ANY),
        _t("ReadyToFly", CB_RPM_AT_ARMING_VALID, comb=ALL),
    ],
    "ReadyToFly": [
        _t("ExceptFreeFall", CB_EMERGENCY_STOP | CB_MOTORS_NOT_RESPONDING, comb=ANY),
        _t("PreFlChecksNotPassed", CB_IS_TUMBLED | CB_PREFLIGHT_TIMEOUT | CB_DECK_FAULT, CB_ARMED, comb=ANY),
        _t("Flying", CB_IS_FLYING, comb=ALL),
    ],
    "Flying": [
        _t(
            "ExceptFreeFall",
            CB_COMMANDER_WDT_TIMEOUT | CB_EMERGENCY_STOP | CB_DECK_FAULT | CB_MOTORS_NOT_RESPONDING,
            comb=ANY,
        ),
        _t("Crashed", CB_IS_TUMBLED, comb=ANY),
        _t("Reset", CB_NONE, CB_ARMED, comb=ALL),
        _t("WarningLevelOut", CB_COMMANDER_WDT_WARNING, comb=ALL),
        _t("Landed", CB_NONE, CB_IS_FLYING, comb=ALL),
    ],
    "Landed": [
        _t("Reset", CB_LANDING_TIMEOUT, CB_ARMED, comb=ANY),
        _t("ExceptFreeFall", CB_MOTORS_NOT_RESPONDING, comb=ALL),
        _t("Flying", CB_IS_FLYING, comb=ALL),
    ],
    "Reset": [_t("PreFlChecksNotPassed", comb=ALWAYS)],
    "WarningLevelOut": [
        _t(
            "ExceptFreeFall",
            CB_COMMANDER_WDT_TIMEOUT | CB_IS_TUMBLED | CB_EMERGENCY_STOP | CB_DECK_FAULT,
            comb=ANY,
        ),
        _t("ExceptFreeFall", CB_MOTORS_NOT_RESPONDING, comb=ALL),
        _t("Flying", CB_NONE, CB_COMMANDER_WDT_WARNING | CB_COMMANDER_WDT_TIMEOUT, comb=ALL),
    ],
    "ExceptFreeFall": [_t("Locked", comb=ALWAYS)],
    "Locked": [_t("Locked", comb=NEVER, block_comb=ALWAYS)],
    "Crashed": [
        _t("PreFlChecksNotPassed", CB_NONE, CB_CRASHED | CB_IS_TUMBLED, comb=ALL),
        _t("Locked", CB_EMERGENCY_STOP, comb=ALL),
    ],
}


def _all_set(conditions: int, req: int) -> bool:
    return (~conditions & req) == 0


def _any_set(conditions: int, req: int) -> bool:
    return (conditions & req) != 0


def conditions_met(conditions: int, req: int, neg: int, combiner: int) -> bool:
    if combiner == ALL:
        return _all_set(conditions, req) and not _any_set(conditions, neg)
    if combiner == ANY:
        return _any_set(conditions, req) or not _all_set(conditions, neg)
    return combiner == ALWAYS


def state_update(table: dict, state: str, conditions: int) -> str:
    """supervisorStateUpdate: the first valid transition of the state's list, else the same state."""
    for new, trig, neg, comb, block, neg_block, block_comb in table[state]:
        if conditions_met(conditions, trig, neg, comb) and not conditions_met(
            conditions, block, neg_block, block_comb
        ):
            return new
    return state
