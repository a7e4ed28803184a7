#!/usr/bin/env python3
"""The seed's manual-mode claim from entry states (issue 11): the pilot model flying the simple
temperature-rate program (sim_core/studies/pilot_model.py) against the automatic TRFCS from the
same state, with a control-law file, and the peaks' differences (the claim: within 10 %). Run from
the repository root:

    python tools/trfcs_manual.py TRFCS_TOML GAMMA_DEG/V_FPS[/HEADING_DEG] ...
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from sim_core.batch import run_batch  # noqa: E402
from sim_core.scenario import scenario_from_dict  # noqa: E402
from sim_core.studies.pilot_model import fly_manual  # noqa: E402
from tools.trfcs_heldout import doc_for, state_change  # noqa: E402

PEAKS = ("Ts_R", "qbar_psf", "nz_g")


def main():
    law = str(Path(sys.argv[1]).resolve())
    for label in sys.argv[2:]:
        scenario = scenario_from_dict(doc_for(law, state_change(label)))
        _, manual = fly_manual(scenario)
        auto = run_batch(scenario).summary
        cells = []
        for key in PEAKS:
            a, m = auto["peaks"][key]["value"], manual["peaks"][key]["value"]
            cells.append(f"{key} {a:.2f} / {m:.2f} ({100 * (m / a - 1):+.1f} %)")
        print(f"{label:16s} manual ends {manual['end_reason']}; automatic / manual: " + ", ".join(cells))


if __name__ == "__main__":
    main()
