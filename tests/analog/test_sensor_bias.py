"""The nose sensor's temperature-rate bias (scenario key dispersion.tdot_sensor_bias_R_s, a
Monte Carlo dispersion of the sweeps): what it is, and what it does to the TRFCS.

- With the attitude held (control mode fixed) the sensor feeds nothing that flies: the
  trajectory is bit-identical and the Tdot_R_s channel reads exactly the bias higher.
- Under the TRFCS the loop believes the sensor. Reading high (+0.5 R/s), it takes the entry
  for a descent that heats too fast and flies higher: lower peak dynamic pressure. Reading low
  (-0.5 R/s), the reverse: lower, hotter, a higher peak q. (Measured with the guidance loops
  open, so the pitch loop alone answers: peak q 101.9 and 120.2 psf against 110.6; peak Ts
  3,698 R against 3,509 at -0.5. With them closed the down-range loop now makes up most of the
  range the bias costs, and with it the low, hot end of the entry: peak q 109.3 and 107.5 psf.)
- The 3dof model has no sensor: a bias there is refused, not ignored.
"""

import copy
import tomllib

import numpy as np
import pytest

from sim_core import variables as C
from sim_core.batch import run_batch
from sim_core.scenario import ScenarioError, resolve_scenario_path, scenario_from_dict

I = C.CHANNEL_NAMES.index


def _doc(name, bias, **run):
    doc = copy.deepcopy(tomllib.loads(resolve_scenario_path(name).read_text()))
    doc.setdefault("dispersion", {})["tdot_sensor_bias_R_s"] = bias
    doc["run"].update(run)
    return doc


def _fly(name, bias, **run):
    return run_batch(scenario_from_dict(_doc(name, bias, **run))).rows


def test_held_attitude_reads_the_bias_and_flies_the_same():
    plain, biased = _fly("nominal_fixed", 0.0, tf_s=600.0), _fly("nominal_fixed", 0.5, tf_s=600.0)
    assert plain.shape == biased.shape
    for channel in ("h_ft", "v_fps", "alpha_deg", "Ts_R"):
        assert np.array_equal(plain[:, I(channel)], biased[:, I(channel)]), channel
    # one addition of 0.5 to a number of a few R/s: exact to its last bits
    np.testing.assert_allclose(biased[:, I("Tdot_R_s")] - plain[:, I("Tdot_R_s")], 0.5, atol=1e-9)


def _fly_open_loop(bias):
    doc = _doc("nominal", bias)
    doc["control"]["guidance"] = False  # the pitch loop's answer, not the down-range loop's
    return run_batch(scenario_from_dict(doc)).rows


@pytest.fixture(scope="module")
def auto_entries():
    return {b: _fly_open_loop(b) for b in (-0.5, 0.0, 0.5)}


def test_the_trfcs_believes_its_sensor(auto_entries):
    peak_q = {b: rows[:, I("qbar_psf")].max() for b, rows in auto_entries.items()}
    peak_ts = {b: rows[:, I("Ts_R")].max() for b, rows in auto_entries.items()}
    assert peak_q[0.5] < peak_q[0.0] < peak_q[-0.5], peak_q
    assert peak_ts[-0.5] > peak_ts[0.0] + 20.0, peak_ts  # reading cool, it lets the heating run


def test_a_bias_in_the_3dof_model_is_refused():
    with pytest.raises(ScenarioError, match="tdot_sensor_bias_R_s.*no temperature sensor"):
        scenario_from_dict(_doc("nominal_3dof", 0.5))
    with pytest.raises(ScenarioError, match="tdot_sensor_bias_R_s"):
        scenario_from_dict(_doc("nominal", 50.0))  # beyond +/-20 R/s: not a bias, a broken sensor
