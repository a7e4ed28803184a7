#!/usr/bin/env python3
"""Re-fly a hybrid Monte Carlo's runs (a sweep's results.csv: its initial.* and dispersion.*
columns on the `nominal` scenario) with a control-law file, every telemetry row kept, and print
the claims a sweep's table does not hold: the climb after the first pull-out and the pitch
swings, beside the miss and the peaks (issue 11; docs/trfcs_design.md). Runs fly in hybrid fans
in two processes. Run from the repository root:

    python run_sim.py sweep monte_carlo_corridor --out DIR --workers 2
    python tools/trfcs_mc_refly.py assets/trfcs.toml DIR/results.csv [FIRST-LAST] [OUT.json]
"""

import csv
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from sim_core.studies.entry_claims import fly_metrics_many  # noqa: E402
from tools.trfcs_heldout import doc_for  # noqa: E402

SECTIONS = ("initial", "dispersion")  # the columns a Monte Carlo over the scenario keys varies


def change_of(row):
    """The scenario sections a results.csv row changed from `nominal`."""
    change = {}
    for column, value in row.items():
        section, _, key = column.partition(".")
        if section in SECTIONS and key:
            change.setdefault(section, {})[key] = float(value)
    return change


def main():
    trfcs = str(Path(sys.argv[1]).resolve())
    rows = list(csv.DictReader(open(sys.argv[2], newline="")))
    if len(sys.argv) > 3 and sys.argv[3]:
        first, last = (int(x) for x in sys.argv[3].split("-"))
        rows = rows[first:last]
    docs = [doc_for(trfcs, change_of(r)) for r in rows]
    with ProcessPoolExecutor(2) as pool:
        halves = list(pool.map(fly_metrics_many, [docs[0::2], docs[1::2]]))
    res = [None] * len(docs)
    res[0::2], res[1::2] = halves
    miss = np.array([m["miss_nm"] for m in res])
    cross = np.abs([m["final_crtg_nm"] for m in res])
    rise = np.array([m["rise_ft"] for m in res])
    swings = np.array([m["pitch_swings"] for m in res])
    print(f"{len(res)} runs: miss median {np.median(miss):.1f} nm, p95 {np.percentile(miss, 95):.1f}, "
          f"p99 {np.percentile(miss, 99):.1f}, max {miss.max():.1f}; cross range > 2 nm: {int((cross > 2).sum())}")
    print(f"climb after the first pull-out >= 1,000 ft: {int((rise >= 1000).sum())} runs (median {np.median(rise):.0f} ft, "
          f"max {rise.max():.0f}); more than 4 pitch swings: {int((swings > 4).sum())}")
    print(f"peaks: nz {max(m['peak_nz_g'] for m in res):.2f} g, qbar {max(m['peak_qbar_psf'] for m in res):.1f} psf, "
          f"Ts {max(m['peak_Ts_R'] for m in res):.0f} R")
    if len(sys.argv) > 4:
        Path(sys.argv[4]).write_text(json.dumps([dict(r, **m) for r, m in zip(rows, res)], indent=1))


if __name__ == "__main__":
    main()
