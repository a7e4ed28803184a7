"""What if the pilot had taken the TRFCS to manual at 300 s and commanded a temperature rate of
+5 degR/s? The nominal entry flown twice to 400 s, the second time with that change, compared
from the recordings.

    python docs/examples/what_if.py 'http://127.0.0.1:8000/instructor?token=...'
"""
import sys

import numpy as np

from cockpit.client import Client

CHANGE_S, UNTIL_S = 300.0, 400.0
CHANNELS = ["h_ft", "v_fps", "gamma_deg", "T_R", "Tdot_R_s"]


def fly(c: Client, change: bool):
    c.press("IC")  # a new flight: the machine rebuilt at the initial conditions, time at 0
    c.wait_until(mode="IC")
    c.time_scale(20)
    c.press("OP")
    c.wait_until(t_s=CHANGE_S - 1.0, timeout_s=120)
    c.press("HOLD")  # stop on a frame boundary, so the change takes effect there, exactly
    held = c.wait_until(mode="HOLD")
    if change:
        c.takeover(True)  # the instructor flies the pilot's controls
        c.control("manual")
        c.slider("tdot_cmd", 5.0)
    c.press("OP")
    c.wait_until(t_s=UNTIL_S, timeout_s=120)
    c.press("HOLD")
    c.wait_until(mode="HOLD")
    if change:
        c.takeover(False)
    return held["t_s"], c.history(CHANNELS, start_s=held["t_s"], end_s=UNTIL_S)


with Client(sys.argv[1]) as c:
    t_base, base = fly(c, change=False)
    t_what, what = fly(c, change=True)

n = min(len(base), len(what))
assert np.array_equal(base["t_s"][:n], what["t_s"][:n])  # the same frames: DLT 1 s at 20x
print(f"manual, tdot_cmd +5 degR/s from T = {t_what:.0f} s; at T = {what['t_s'][n - 1]:.0f} s:")
for name in CHANNELS:
    print(f"  {name:10s} nominal {base[name][n - 1]:12.3f}   what-if {what[name][n - 1]:12.3f}   "
          f"difference {what[name][n - 1] - base[name][n - 1]:+10.3f}")
