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
    return held["t_s"], c.history(CHANNELS, start_s=CHANGE_S - 10.0, end_s=UNTIL_S)


with Client(sys.argv[1]) as c:
    t_base, base = fly(c, change=False)
    t_what, what = fly(c, change=True)

# the two flights' frames (DLT 1 s at 20x) compared at the last time both recorded
t_end = np.intersect1d(base["t_s"], what["t_s"])[-1]
b, w = base[base["t_s"] == t_end][0], what[what["t_s"] == t_end][0]
print(f"manual, tdot_cmd +5 degR/s from T = {t_what:.0f} s; at T = {t_end:.0f} s:")
for name in CHANNELS:
    print(f"  {name:10s} nominal {b[name]:12.3f}   what-if {w[name]:12.3f}   difference {w[name] - b[name]:+10.3f}")
