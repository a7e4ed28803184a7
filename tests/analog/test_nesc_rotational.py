"""The analog section against the NASA NESC 6-DOF check-case 02: a tumbling brick with no
aerodynamic damping (and no aerodynamic force or moment at all), dropped at rest over the
rotating WGS-84 Earth with p, q, r = 10, 20, 30 deg/s (NASA/TM-2015-218675). It checks Euler's
equations (body rates relative to inertial space) and the attitude kinematics relative to the
local north-east-down frame, which turns at the Earth's rate.

Reference: the spread of the four NASA simulations (tests/data/nesc/Atmos_02_sim_*.csv,
min/max envelope at every 1 s over 0-30 s), widened by a margin. Angles are unwrapped against
simulation 01 before the envelope is taken (no channel comes near +/-180 deg apart, the
simulations differ by 3.7 deg at most). The envelope is wide in the Euler angles because
simulation 02 departs from the others by up to 3.2 deg (pitch), 3.7 deg (roll), 1.2 deg (yaw);
01 and 04 agree to 1e-6 deg and 06 is within 0.01 deg of them. Where their curves cross the
envelope is narrow, and that is where the measured deviations below sit.

Measured (pytest -s prints them):

- body rates: inside the envelope at every step and fidelity (0.0012, 0.0047, 0.0030 deg/s wide
  at most for r, q, p; we are within 6e-4 deg/s of the median). Margin 0.001 deg/s, a third of
  the spread; a wrong inertia term or sign in eqs. 42-44 moves the rates by degrees/s.
- Euler angles: the attitude the analog integrates lies inside the envelope (read from the
  quaternion at the frame time; the "1965" D-A word quantisation of the frame rate costs 5e-4
  deg against simulation 01). The telemetry angles were once one analog step stale (written
  from the derivatives of the start of the last step: up to 40 deg/s * h, 0.0325 deg outside at
  the default step), which a 0.02 deg margin at the finest step had to allow; the machine now
  evaluates the analog outputs at the telemetry instant, and both steps are held to 0.002 deg.
  Measured (2026-12-17): worst outside 0 ("1965", both steps; 1e-6 deg psi at h = 2/2560 s),
  1.1e-5 deg ("ideal", h = 1/2560 s) and 4.6e-5 deg ("ideal", h = 2/2560 s). The margin is the
  "1965" quantisation's 5e-4 deg times four; the stale-angle lag (0.016 deg at h = 1/2560 s)
  and a frame-rate term left out of the quaternion kinematics (omega = 0: 0.12 deg outside) or
  with the wrong sign (0.25 deg) all fail it.

Both fidelities ("1965": sampled, held and quantised transfers; "ideal") are flown.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest

from tests.reference import nesc
from tests.reference.telemetry import at_times

ROOT_PATH = Path(__file__).resolve().parents[2]
SCENARIO_PATH = ROOT_PATH / "assets" / "scenarios" / "nesc_02_tumbling_brick.toml"
TIMES_S = np.arange(0.0, 30.0 + 1e-9, 1.0)

# our telemetry channel -> NESC column
ANGLES = {
    "theta_deg": "eulerAngle_deg_Pitch",
    "phi_deg": "eulerAngle_deg_Roll",
    "psi_deg": "eulerAngle_deg_Yaw",
}
RATES = {
    "p_dps": "bodyAngularRateWrtEi_deg_s_Roll",
    "q_dps": "bodyAngularRateWrtEi_deg_s_Pitch",
    "r_dps": "bodyAngularRateWrtEi_deg_s_Yaw",
}
FIDELITIES = ("1965", "ideal")
DEFAULT_STEP_S = 2.0 / 2560.0
FINE_STEP_S = 1.0 / 2560.0
# margins outside the simulations' envelope (see the module docstring for why)
ANGLE_MARGIN_DEG = 0.002  # at both steps (see the module docstring)
RATE_MARGIN_DPS = 0.001

_RUNS: dict = {}


def telemetry(fidelity: str, step_s: float) -> dict:
    key = (fidelity, step_s)
    if key not in _RUNS:
        from sim_core.batch import run_batch
        from sim_core.scenario import scenario_from_dict

        doc = tomllib.loads(SCENARIO_PATH.read_text())
        doc["run"]["fidelity"] = fidelity
        doc["run"]["analog_step_s"] = step_s
        _RUNS[key] = run_batch(scenario_from_dict(doc, name=SCENARIO_PATH.stem)).telemetry
    return _RUNS[key]



def _wrap_deg(a):
    return (np.asarray(a) + 180.0) % 360.0 - 180.0


def deviation(tm: dict, channel: str, column: str, angle: bool):
    """(deviation outside the envelope at each time, envelope width at each time)."""
    sims = nesc.samples(2, column, TIMES_S)
    ours = at_times(tm, channel, TIMES_S)
    if angle:  # unwrap everything against simulation 01
        base = sims["01"]
        sims = {k: base + _wrap_deg(v - base) for k, v in sims.items()}
        ours = base + _wrap_deg(ours - base)
    stack = np.vstack(list(sims.values()))
    lo, hi = stack.min(axis=0), stack.max(axis=0)
    return nesc.deviation_from_envelope(ours, lo, hi), hi - lo


def _check(tm, channels, angle, margin, label):
    lines, failures = [], []
    for channel, column in channels.items():
        dev, width = deviation(tm, channel, column, angle)
        i = int(np.argmax(dev))
        line = (f"{label} {channel}: worst {dev[i]:.3g} outside at t = {TIMES_S[i]:g} s "
                f"(envelope width there {width[i]:.3g}, widest {width.max():.3g}; margin {margin:g})")
        lines.append(line)
        if dev[i] > margin:
            failures.append(line)
    print("\n" + "\n".join(lines))
    assert not failures, "\n".join(failures)


@pytest.mark.parametrize("fidelity", FIDELITIES)
@pytest.mark.parametrize("step_s", (FINE_STEP_S, DEFAULT_STEP_S))
def test_body_rates_within_nesc_envelope(fidelity, step_s):
    tm = telemetry(fidelity, step_s)
    _check(tm, RATES, False, RATE_MARGIN_DPS, f"[{fidelity} h={step_s * 2560:g}/2560 s]")


@pytest.mark.parametrize("fidelity", FIDELITIES)
@pytest.mark.parametrize("step_s", (FINE_STEP_S, DEFAULT_STEP_S))
def test_euler_angles_within_nesc_envelope(fidelity, step_s):
    tm = telemetry(fidelity, step_s)
    _check(tm, ANGLES, True, ANGLE_MARGIN_DEG, f"[{fidelity} h={step_s * 2560:g}/2560 s]")


def test_translation_is_case_01():
    """No aerodynamic force acts: the brick falls as case 01's sphere (the check-case's own
    altitude matches case 01's to 1e-4 ft). Loose margin: the digital section's fall is tested
    tightly in tests/digital/test_nesc_translational.py."""
    tm = telemetry("1965", DEFAULT_STEP_S)
    lo, hi = nesc.envelope(2, "altitudeMsl_ft", TIMES_S)
    dev = nesc.deviation_from_envelope(at_times(tm, "h_ft", TIMES_S), lo, hi)
    assert dev.max() < 0.01, f"altitude {dev.max():.3g} ft outside the case 02 envelope"
