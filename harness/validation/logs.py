"""Loading and checking flight logs (the column layout of harness/data/README.md).

A flight log has named columns t_s, x_sp_m, y_sp_m, z_sp_m, yaw_sp_deg, x_m, y_m, z_m, roll_deg, pitch_deg
(right-handed, positive nose down), yaw_deg and m1_pwm..m4_pwm. A user's setpoint CSV needs only t_s and
x_sp_m, y_sp_m, z_sp_m (yaw_sp_deg and an `active` 0/1 column are optional). Every problem is a ValueError
whose message names the file, the column and the row, never a traceback.
"""

from __future__ import annotations

from pathlib import Path

from harness.cosim.csvtable import Table, read_table
from harness.cosim.setpoints import SETPOINT_COLUMNS

POSE_COLUMNS = ("x_m", "y_m", "z_m", "roll_deg", "pitch_deg", "yaw_deg")
PWM_COLUMNS = ("m1_pwm", "m2_pwm", "m3_pwm", "m4_pwm")
LOG_COLUMNS = (*SETPOINT_COLUMNS, "yaw_sp_deg", *POSE_COLUMNS, *PWM_COLUMNS)


def load_flight_log(path: str | Path) -> Table:
    """A flight log with setpoints, logged pose and PWM, for validation (harness/data/README.md layout)."""
    return read_table(path, LOG_COLUMNS)
