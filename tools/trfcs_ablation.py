#!/usr/bin/env python3
"""What each element of the TRFCS design does: fly the nominal entry, the steep dispersion, the
nominal entry with its guidance failing hard-over at 100 s, the nominal entry with 12 % more
drag and the fast steep entry (-1.8 deg, 24,500 ft/s), with one element changed at a time (on
all cores), and print the seed's figures of merit. Writes nothing but temporary control-law
files. Run from the repository root:

    python tools/trfcs_ablation.py [--markdown] [--only TEXT]   (--only: the variants whose label holds TEXT, and the design)
"""

import copy
import re
import sys
import tempfile
import tomllib
from pathlib import Path


ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sim_core.studies.entry_claims import rise_after_first_pullout_ft  # noqa: E402
from sim_core.batch import run_batch  # noqa: E402
from sim_core.scenario import resolve_scenario_path, scenario_from_dict  # noqa: E402

VARIANTS = {
    "design (assets/trfcs.toml)": {},
    "short-period gain 0.2 (before the Monte Carlo)": {"k_alpha_tdot_deg_per_R_s": "0.2"},
    "short-period gain 0.4": {"k_alpha_tdot_deg_per_R_s": "0.4"},
    "no skip path (k_ph = 0)": {"k_alpha_tdot_slow_deg_per_R_s": "0.0"},
    "no skip-path lead (issue 11)": {"skip_lead_s": "[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]"},
    "skip-path lead 4 s": {"skip_lead_s": "[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 4.0, 4.0, 4.0, 4.0]"},
    "the ninth session's pull-out (skip-path lead 8 s, floor 15 deg, skip bank 30 deg per R/s + climb term 1.0 from 15 ft/s, bank limit 60 deg)": {
        "skip_lead_s": "[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 8.0, 8.0, 8.0, 8.0]",
        "alpha_min": "[10.0, 10.0, 14.0, 15.0, 15.0, 15.0, 15.0, 15.0, 15.0, 15.0, 15.0, 15.0]",
        "k_alpha_hdot_deg_per_fps": "0.0", "k_mu_skip_deg_per_R_s": "30.0", "k_mu_skip_hdot_deg_per_fps": "1.0",
        "skip_bank_sink_fps": "15.0", "mu_max_deg": "60.0"},
    "no skip bank (before the ninth session)": {"k_mu_skip_deg_per_R_s": "0.0", "k_mu_skip_hdot_deg_per_fps": "0.0",
                                                "skip_bank_sink_fps": "0.0", "skip_bank_side_nm": "0.0"},
    "skip bank at 100 deg per R/s": {"k_mu_skip_deg_per_R_s": "100.0"},
    "pull-out hdot term on (0.3 deg per ft/s)": {"k_alpha_hdot_deg_per_fps": "0.3"},
    "skip bank and hdot term on, floor 12 deg near circular speed, k_dr 0.012 (trfcs_skip_bank.toml)": {
        "k_mu_skip_deg_per_R_s": "100.0", "k_alpha_hdot_deg_per_fps": "0.3", "k_dr_R_s_per_nm": "0.012",
        "alpha_min": "[10.0, 10.0, 14.0, 15.0, 15.0, 15.0, 15.0, 14.0, 12.0, 12.0, 12.0, 12.0]"},
    "fourth pass: skip bank 100 deg per R/s + climb term 0.5 deg per ft/s from a 30 ft/s sink, side from the cross range beyond 15 nm, hdot term, floor 12 deg (trfcs_skip_bank.toml)": {
        "k_mu_skip_deg_per_R_s": "100.0", "k_alpha_hdot_deg_per_fps": "0.3", "k_mu_skip_hdot_deg_per_fps": "0.5",
        "skip_bank_sink_fps": "30.0", "skip_bank_side_nm": "15.0",
        "alpha_min": "[10.0, 10.0, 14.0, 15.0, 15.0, 15.0, 15.0, 14.0, 12.0, 12.0, 12.0, 12.0]"},
    "fourth pass without the climb term": {
        "k_mu_skip_deg_per_R_s": "100.0", "k_alpha_hdot_deg_per_fps": "0.3", "skip_bank_side_nm": "15.0",
        "alpha_min": "[10.0, 10.0, 14.0, 15.0, 15.0, 15.0, 15.0, 14.0, 12.0, 12.0, 12.0, 12.0]"},
    "pitch jets only below 10 psf (before issue 11)": {"pitch_qbar_max_psf": "10.0"},
    "skip path filter 3 s": {"tdot_slow_filter_tau_s": "3.0"},
    "skip gain not cut at low V": {"slow_gain_scale": "[1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]"},
    "skip damper cut as the guidance is (slow_gain_scale = guidance_alpha_scale, before the ninth session)": {
        "slow_gain_scale": "[0.1, 0.1, 0.2, 0.3, 0.5, 0.7, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]"},
    "alpha floor 28 deg": {"alpha_min": "[10.0, 10.0, 14.0, 18.0, 22.0, 25.0, 28.0, 28.0, 28.0, 28.0, 28.0, 28.0]"},
    "alpha ceiling 65 deg": {"alpha_max": "[30.0, 30.0, 35.0, 42.0, 48.0, 52.0, 60.0, 65.0, 65.0, 65.0, 65.0, 65.0]"},
    "no qbar limiter": {"k_qbar_deg_per_psf": "0.0"},
    "no nz limiter": {"k_nz_deg_per_g": "0.0"},
    "no down-range loop": {"k_dr_R_s_per_nm": "0.0"},
    "guidance bias not faded near Ts limit": {"ts_guidance_limit_R": "1.0e9"},
    "no bank rate limit": {"bank_rate_max_deg_s": "1000.0", "bank_command_tau_s": "0.01"},
    "roll/yaw jets only below 10 psf": {"qbar_max_psf": "10.0"},
    "no range bank (before the seventh session's range bank)": {"k_mu_range_deg_per_nm": "0.0", "k_mu_range_i_deg_per_nm_s": "0.0",
                                                                "range_bank_predictive": "0.0"},
    "range bank without its predicted part": {"range_bank_predictive": "0.0"},
    "predicted range bank off near circular speed (its scale = range_bank_scale)": {
        "range_bank_predicted_scale": "[1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0]"},
    "predicted range bank near circular speed, not waiting for the pull-out": {"range_bank_predict_sink_fps": "0.0"},
    "range bank limit at k g, not k^3 g (exponent 1)": {"range_bank_nz_ld_exponent": "1.0"},
    "profile reserve for every vehicle (span 0)": {"profile_reserve_ld_span": "0.0"},
    "range bank without its load-factor limit (assets/trfcs_range_bank.toml)": {"range_bank_nz_g": "0.0"},
    "no profile reserve": {"profile_reserve_nm": "[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]"},
    "cross-range gain not scheduled (before the cross-range law)": {
        "cross_range_gain_scale": "[1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]"},
}


CASES = (("nominal", None), ("steep", ("initial", "flight_path_deg", -1.5)), ("wild", "wild"),
         ("drag+12%", ("dispersion", "cd_scale", 1.12)),
         ("fast steep", (("initial", "flight_path_deg", -1.8), ("initial", "velocity_fps", 24500.0))))


def _fly(doc):
    """One entry's row of figures (a process-pool worker: the telemetry stays in the worker)."""
    result = run_batch(scenario_from_dict(doc))
    s = result.summary
    return (f"{rise_after_first_pullout_ft(result.rows):.0f}", f"{s['peaks']['Ts_R']['value']:.0f}",
            f"{s['peaks']['qbar_psf']['value']:.0f}", f"{s['peaks']['nz_g']['value']:.2f}",
            f"{s['final']['rtg_nm']:.1f}", "" if s["end_reason"] == "end_of_entry_velocity" else s["end_reason"])


def main():
    from concurrent.futures import ProcessPoolExecutor

    markdown = "--markdown" in sys.argv[1:]  # the rows of docs/trfcs_design.md's table
    only = sys.argv[sys.argv.index("--only") + 1] if "--only" in sys.argv[1:] else None
    design = (ROOT / "assets" / "trfcs.toml").read_text()
    base = tomllib.loads(resolve_scenario_path("nominal").read_text())
    if not markdown:
        print(f"{'variant':30s} {'case':9s} {'skip ft':>8s} {'Ts R':>6s} {'qbar':>6s} {'nz':>5s} {'miss nm':>8s}")
    with tempfile.TemporaryDirectory() as tmp:
        jobs = []
        for n, (label, subs) in enumerate(VARIANTS.items()):
            if only and subs and only not in label:
                continue
            text = design
            for key, value in subs.items():
                text, count = re.subn(rf"^({key}\s*=\s*)[^#\n]+", rf"\g<1>{value}  ", text, flags=re.M)
                assert count == 1, key
            path = Path(tmp) / f"variant{n}.toml"
            path.write_text(text)
            for case, mod in CASES:
                doc = copy.deepcopy(base)
                doc["control"]["trfcs"] = str(path)
                if mod == "wild":
                    doc["events"] = [{"t_s": 100.0, "failure": "guidance_wild"}]
                elif mod:
                    for section, key, value in (mod if isinstance(mod[0], tuple) else (mod,)):
                        doc.setdefault(section, {})[key] = value
                jobs.append(((label, case), doc))
        with ProcessPoolExecutor() as pool:  # all cores: the entries are independent
            for (label, case), figures in zip((j[0] for j in jobs), pool.map(_fly, [j[1] for j in jobs])):
                cells = (label, case) + figures
                if markdown:
                    print("| " + " | ".join(cells) + " |", flush=True)
                else:
                    print(f"{cells[0]:30s} {cells[1]:9s} {cells[2]:>8s} {cells[3]:>6s} {cells[4]:>6s} {cells[5]:>5s} "
                          f"{cells[6]:>8s}  {cells[7]}", flush=True)


if __name__ == "__main__":
    main()
