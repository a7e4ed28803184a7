"""A scripted instructor: IC, a TIC (one refused, one taken), OP, HOLD and DUMP.

    python docs/examples/instructor_session.py 'http://127.0.0.1:8000/instructor?token=...'
"""
import sys

from cockpit.client import Client, CommandRefused

with Client(sys.argv[1]) as c:  # the instructor's URL as serve prints it: role and token from it
    c.press("IC")
    c.wait_until(mode="IC")
    initial = c.hello["session"]["initial"]  # the scenario's initial conditions
    try:
        c.tic(**{**initial, "altitude_ft": -1.0, "latitude_deg": 91.0})
    except CommandRefused as refused:
        for field, message in refused.fields.items():
            print(f"TIC refused: {field}: {message}")
    c.tic(**{**initial, "altitude_ft": initial["altitude_ft"] - 10000.0})  # 10,000 ft lower
    c.time_scale(20)
    c.press("OP")
    c.wait_until(t_s=120.0, timeout_s=60)
    c.press("HOLD")  # at the next frame boundary
    held = c.wait_until(mode="HOLD")
    c.press("DUMP")
    dump = c.wait_dump()
    v = dump["values"]  # the 26 print-out variables, by channel name
    print(f"DUMP at T = {v['t_s']:.1f} s (frame {dump['frame']}): H = {v['h_ft']:.0f} ft, "
          f"V = {v['v_fps']:.0f} ft/s, ALPHA = {v['alpha_deg']:.2f} deg, TS = {v['Ts_R']:.0f} R")
    assert abs(v["h_ft"] - held["h_ft"]) < 0.1  # what the teletype typed is the frozen frame
