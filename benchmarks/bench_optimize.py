#!/usr/bin/env python3
"""Speed of the optimization study (run_sim.py optimize): candidates per minute and hybrid
cases per second, serial against the process pool, on a small study of assets/optimize/corridor.toml's
parameters over N cases; the serial study's cases fly in a hybrid fan, and with --one-by-one the
same serial study is also flown with each case alone through run_batch (as before the fan). It
measures, it asserts nothing; on a shared box report the ratio.

    python benchmarks/bench_optimize.py [--trials 3] [--cases 4] [--workers 2] [--one-by-one]
"""

import argparse
import sys
import tempfile
import time
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sim_core.studies import entry_claims  # noqa: E402
from sim_core.studies.optimize import run_study, spec_from_dict  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--trials", type=int, default=3)
    parser.add_argument("--cases", type=int, default=4)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--one-by-one", action="store_true", help="also the serial study with each case alone")
    args = parser.parse_args()
    doc = tomllib.loads((ROOT / "assets" / "optimize" / "corridor.toml").read_text())
    gammas = [-0.9 - 1.1 * i / max(1, args.cases - 1) for i in range(args.cases)]
    doc["cases"] = {"base": "nominal", "grid": {"initial.flight_path_deg": gammas}}
    doc["trials"] = args.trials
    spec = spec_from_dict(doc, spec_dir=ROOT / "assets" / "optimize")
    flights = (args.trials + 1) * args.cases  # the baseline design flies the cases too
    results = {}
    modes = [("serial", {"serial": True}), (f"pool x{args.workers}", {"workers": args.workers})]
    if args.one_by_one:
        modes.append(("one by one", {"serial": True}))
    for label, kw in modes:
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            if label == "one by one":  # each case alone through run_batch, as the study flew before the fan
                fan = entry_claims.fly_metrics_many
                entry_claims.fly_metrics_many = lambda docs: [entry_claims.fly_metrics(d) for d in docs]
                try:
                    run_study(spec, Path(tmp) / "study", progress=False, **kw)
                finally:
                    entry_claims.fly_metrics_many = fan
            else:
                run_study(spec, Path(tmp) / "study", progress=False, **kw)
            wall = time.perf_counter() - t0
        results[label] = wall
        print(f"{label:10s} {args.trials} trials x {args.cases} cases ({flights} hybrid entries): {wall:7.1f} s, "
              f"{flights / wall:.2f} entries/s, {60 * args.trials / wall:.2f} candidates/min")
    walls = list(results.values())
    print(f"pool / serial speed-up: {walls[0] / walls[1]:.2f}x")
    if args.one_by_one:
        print(f"serial in fans / serial one by one speed-up: {results['one by one'] / results['serial']:.2f}x")


if __name__ == "__main__":
    main()
