"""Seed claim 4: in manual mode a pilot flying a simple temperature-rate program from the panel
(sim_core/studies/pilot_model.py) gets peaks comparable to the automatic mode's."""

import copy
import tomllib

import pytest

from sim_core.batch import run_batch
from sim_core.scenario import resolve_scenario_path, scenario_from_dict
from sim_core.studies.pilot_model import fly_manual

CASES = {
    "nominal": None,
    "shallow": ("initial", "flight_path_deg", -1.0),
    "target_north": ("target", "latitude_deg", 2.0),
}


@pytest.mark.parametrize("case", list(CASES))
def test_manual_peaks_comparable_to_automatic(case):
    doc = tomllib.loads(resolve_scenario_path("nominal").read_text())
    if CASES[case]:
        section, key, value = CASES[case]
        doc[section][key] = value
    scenario = scenario_from_dict(copy.deepcopy(doc))
    _, manual = fly_manual(scenario)
    auto = run_batch(scenario).summary
    assert manual["end_reason"] == "end_of_entry_velocity"
    peak = lambda s, k: s["peaks"][k]["value"]  # noqa: E731
    # the claim: within 10 % of the automatic entry's peaks. Stagnation temperature held
    # tighter, to 5 % (3 % before the down-range pass: the automatic entry now spends heating, up
    # to the guidance's 3,725 R allowance, to buy back range the pilot's simple program leaves:
    # target_north's automatic peak 3,642 R against the pilot's 3,509, -3.7 %, and a miss of 4.8
    # nm against 23.4 before). Measured 2026-12-17 before that pass:
    # Ts 0.0 / 0.0 / -1.1 %, qbar 0.0 / +3.4 / -1.1 %, nz 0.0 / -0.3 / -0.1 % (nominal, shallow,
    # target_north; also -1.7 deg / 24,400 ft/s, not flown here: 0.0, +3.6, -0.4 %)
    assert peak(manual, "Ts_R") == pytest.approx(peak(auto, "Ts_R"), rel=0.05)
    assert peak(manual, "qbar_psf") == pytest.approx(peak(auto, "qbar_psf"), rel=0.10)
    assert peak(manual, "nz_g") == pytest.approx(peak(auto, "nz_g"), rel=0.10)
    assert peak(manual, "nz_g") < 3.0 and peak(manual, "qbar_psf") < 400.0
    # the pilot brings the vehicle to the end-of-entry point, less precisely than the guidance
    assert abs(manual["final"]["rtg_nm"]) < 75.0 and abs(manual["final"]["crtg_nm"]) < 5.0
