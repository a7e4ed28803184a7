"""A Jupyter-style plot of a live flight: altitude, speed and angle of attack as they arrive
(three channels at 10 Hz), over the flight's recording read back from the server.

    python docs/examples/live_plot.py 'http://127.0.0.1:8000/instructor?token=...' [live_flight.png]
"""
import sys

import matplotlib

matplotlib.use("Agg")  # a PNG; in a notebook, leave this out and the figure shows inline
import matplotlib.pyplot as plt  # noqa: E402

from cockpit.client import Client  # noqa: E402

out = sys.argv[2] if len(sys.argv) > 2 else "live_flight.png"
with Client(sys.argv[1]) as c:
    c.press("IC")
    c.wait_until(mode="IC")
    c.time_scale(20)
    c.press("OP")
    live = []
    for frame in c.subscribe(["h_ft", "v_fps", "alpha_deg"], rate_hz=10):
        live.append(frame)  # a notebook would redraw here
        if frame["t_s"] >= 200.0:
            break
    c.press("HOLD")
    c.wait_until(mode="HOLD")
    rec = c.history(["h_ft", "v_fps", "alpha_deg"])  # every digital frame of the flight

fig, axes = plt.subplots(3, 1, sharex=True, figsize=(8, 7))
for ax, name, label in zip(axes, ("h_ft", "v_fps", "alpha_deg"), ("altitude, ft", "speed, ft/s", "alpha, deg")):
    ax.plot(rec["t_s"], rec[name], "-", color="0.6", lw=2, label="recording (every frame)")
    ax.plot([f["t_s"] for f in live], [f[name] for f in live], ".", ms=3, label="live, 10 Hz")
    ax.set_ylabel(label)
    ax.grid(alpha=0.3)
axes[0].legend(loc="upper right")
axes[-1].set_xlabel("simulated time, s")
fig.suptitle(f"live flight: {len(live)} frames received, {len(rec)} recorded")
fig.tight_layout()
fig.savefig(out, dpi=100)
print(f"{out}: {len(live)} live frames, {len(rec)} recorded rows to T = {rec['t_s'][-1]:.0f} s")
