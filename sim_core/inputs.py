"""The operator's inputs by name, listed once: the pilot's sliders with their ranges, the
instructor's failures and the control-mode switch. The executive applies them, scenarios script
them ([[events]]), the cockpit's protocol offers them."""

from __future__ import annotations

from sim_core.analog import state as Y

# the pilot's continuous inputs: name -> (lo, hi) in the unit of the name
PILOT_INPUT_RANGES = {"tdot_cmd_R_s": (-50.0, 50.0), "bank_trim_deg": (-90.0, 90.0)}
FAILURES = ("guidance_frozen", "guidance_wild", "nose_sensor", "jet_stuck_on", "jet_failed_off", "elevator_stuck")
JET_FAILURES = ("jet_stuck_on", "jet_failed_off")  # these take a jet number (1..6)
CONTROL_MODE_NAMES = tuple(Y.CONTROL_MODES)
