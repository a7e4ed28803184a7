"""The hybrid-fidelity switch: the same scenario flown `ideal` (every transfer at every analog
step, no quantisation) and `1965` (the seed's sample rates and holds, the function generator's
one-sample delay, 14-bit converters), with and without Howe's compensation (seed 000: feed
alpha + 1.5 alpha-dot T to the converter)."""

import copy
import re
import tomllib

import numpy as np
import pytest

from sim_core import variables as C
from sim_core.batch import run_batch
from sim_core.scenario import ASSETS_DIR, resolve_scenario_path, scenario_from_dict


def _fly(fidelity, howe, trfcs=None):
    doc = copy.deepcopy(tomllib.loads(resolve_scenario_path("nominal").read_text()))
    doc["run"].update(tf_s=800.0, fidelity=fidelity, howe_compensation=howe)  # through the first pull-out
    if trfcs is not None:
        doc["control"]["trfcs"] = str(trfcs)
    return run_batch(scenario_from_dict(doc)).rows


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    # the shipped law with its range bank off: the range bank is a branch (it acts once the vehicle
    # is long of the profile past a reserve), and a machine difference of a few feet may take one
    # run across it and not the other; the comparison would then measure the law's branch, not the
    # converters (with it on: altitude 102 ft plain, 115 ft Howe, where one run banked briefly).
    # f3's skip bank off too, for the same reason: it banks from a sink rate and a heating deficit,
    # and since the tenth session's pull-out (its climb term at 2.8 deg per ft/s) the 1965 and Howe
    # runs bank differently enough that the altitude's difference is the bank's (90.7 ft plain,
    # 77.6 ft Howe with it on; 131.6 and 54.6 ft with it off, measured 2026-12-25)
    law = (ASSETS_DIR / "trfcs.toml").read_text()
    law = re.sub(r"(?m)^k_mu_skip_deg_per_R_s = .*$", "k_mu_skip_deg_per_R_s = 0.0", law)
    law = re.sub(r"(?m)^k_mu_skip_hdot_deg_per_fps = .*$", "k_mu_skip_hdot_deg_per_fps = 0.0", law)
    law = re.sub(r"(?m)^k_mu_range_deg_per_nm = .*$", "k_mu_range_deg_per_nm = 0.0", law)
    law = re.sub(r"(?m)^k_mu_range_i_deg_per_nm_s = .*$", "k_mu_range_i_deg_per_nm_s = 0.0", law)
    law = re.sub(r"(?m)^range_bank_predictive = .*$", "range_bank_predictive = 0.0", law)
    path = tmp_path_factory.mktemp("law") / "trfcs_no_range_or_skip_bank.toml"
    path.write_text(law)
    return {"ideal": _fly("ideal", False, path), "1965": _fly("1965", False, path), "1965+howe": _fly("1965", True, path)}


def _max_diff(a, b, channel):
    n = min(len(a), len(b))
    i = C.CHANNEL_NAMES.index(channel)
    return float(np.max(np.abs(a[:n, i] - b[:n, i])))


def test_1965_machine_flies_the_same_entry(runs):
    # at twenty times real time the digital frame is 1 s: the attitude it integrates with is held
    # that long, which shifts the fast alpha change after the pull-out in time. The trajectory
    # itself stays within 0.5 % of the altitude (1,000 ft at 250,000 ft) and 1 % of the heating.
    for name in ("1965", "1965+howe"):
        assert _max_diff(runs[name], runs["ideal"], "h_ft") < 1_000.0, name
        assert _max_diff(runs[name], runs["ideal"], "Ts_R") < 35.0, name


def test_howe_compensation_brings_the_1965_machine_closer_to_ideal(runs):
    plain = {ch: _max_diff(runs["1965"], runs["ideal"], ch) for ch in ("h_ft", "alpha_deg", "v_fps")}
    howe = {ch: _max_diff(runs["1965+howe"], runs["ideal"], ch) for ch in ("h_ft", "alpha_deg", "v_fps")}
    # measured with the issue-11 design (range bank off): altitude 295 -> 115 ft, speed 17.1 -> 3.9 ft/s; with the
    # tenth session's pull-out (range and skip banks off) 131.6 -> 54.6 ft, 8.6 -> 3.5 ft/s; asserted as at least a
    # factor 2. Alpha: 1.1 and 1.8 deg. Before issue 11 the entry's alpha rang down to
    # -13 deg after the pull-out, and the 1 s held attitude shifted that ringing by 16.6 deg
    # (Howe: 3.1). The skip-path lead and the pitch jets to 40 psf took the ringing away, so no
    # large alpha error is left for the compensation to remove: both are held under 2 deg.
    assert howe["h_ft"] < 0.5 * plain["h_ft"] and howe["v_fps"] < 0.5 * plain["v_fps"], (plain, howe)
    assert howe["alpha_deg"] < 2.0 and plain["alpha_deg"] < 2.0, (plain, howe)


def _fly_step(step_s):
    doc = copy.deepcopy(tomllib.loads(resolve_scenario_path("nominal").read_text()))
    doc["run"].update(tf_s=800.0, analog_step_s=step_s)
    return run_batch(scenario_from_dict(doc)).rows


def test_a_1_ms_analog_step_flies_the_entry_of_the_default_step():
    # 1 ms does not divide the function generator's 2 SM8 (3.9 ms): each sample is taken at the
    # first analog step on or after its instant, up to 1 ms late. The entry must differ from the
    # default step's (1/1280 s) by no more than the integration error does: halving the default
    # step moved it by 45 ft, 0.73 R, 0.82 deg of alpha before issue 11; with the skip-path lead
    # (a 0.3 s filter inside the skip loop) the half step moves the altitude by 117 ft and the 1 ms
    # step by 118 ft, and the speed by 6.1 and 6.0 ft/s. With the skip bank on (ninth session: it
    # banks from the heating's small deficit after the pull-out, so a step's difference moves when
    # it begins) the half step moves the altitude by 150 ft, Ts by 2.5 R, alpha by 0.77 deg, the
    # speed by 4.2 ft/s; the 1 ms step by 148 ft, 2.5 R, 0.92 deg, 4.0 ft/s. Bound: twice the
    # half-step change, and absolute figures of that size (Ts: 4 R, 0.1 % of the peak).
    default, one_ms, half = _fly_step(1.0 / 1280.0), _fly_step(0.001), _fly_step(1.0 / 2560.0)
    for channel, bound in (("h_ft", 250.0), ("Ts_R", 4.0), ("alpha_deg", 2.0), ("v_fps", 12.0)):
        step_error = _max_diff(half, default, channel)
        change = _max_diff(one_ms, default, channel)
        assert change < max(2.0 * step_error, 1e-9) and change < bound, (channel, change, step_error)
    assert len(one_ms) == len(default)  # the same frames: the digital's schedule is unchanged
