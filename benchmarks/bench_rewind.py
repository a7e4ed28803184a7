#!/usr/bin/env python3
"""The instructor's rewind (sim_core.branching.fork over sim_core.keyframes): the wall time to
stand in HOLD at the start, the middle and the end of a full nominal entry, and the keyframes'
memory per minute of flight.

The nominal entry is flown once at 20x through the executive with its recorder (as the live
session does: keyframes every ``--interval`` simulated seconds, pilot inputs every 60 s so the
re-flights have journal entries to apply). Then each instant is rewound to ``--repeats`` times
(the median printed), with the keyframes and, for the ratio, without them (from the journal's
start: what a rewind would cost without keyframes; once each). Measured and printed, never
asserted; the box is shared, so read the ratios (measured in the same run), not the absolutes.

    /work/venv/bin/python benchmarks/bench_rewind.py [--interval 10] [--repeats 5] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sim_core.branching import ForkSource, fork  # noqa: E402
from sim_core.executive import Executive  # noqa: E402
from sim_core.keyframes import KeyframeStore  # noqa: E402
from sim_core.recorder import Recorder, read_journal  # noqa: E402
from sim_core.scenario import SCENARIOS_DIR, load_scenario  # noqa: E402
from sim_core.dos.timing import TICKS_PER_S  # noqa: E402


def fly(interval_s: float, folder: Path):
    sc = load_scenario(SCENARIOS_DIR / "nominal.toml")
    rec = Recorder(folder, sc)
    ex = Executive(sc, rec, keep_journal=False)
    ex.keyframes = KeyframeStore(interval_s)
    ex.press("OP")
    ex.set_control("manual")
    k = 0
    wall0 = time.perf_counter()
    while ex.mode.name == "OP":
        ex.advance_until(ex.tick + 60 * TICKS_PER_S)
        k += 1
        if ex.mode.name == "OP":
            ex.set_input("tdot_cmd_R_s", (-1.0) ** k * 2.0)
    wall = time.perf_counter() - wall0
    rec.close()
    return ex, rec, wall


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--interval", type=float, default=10.0, help="simulated seconds between keyframes (10)")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        ex, rec, fly_wall = fly(args.interval, Path(tmp) / "run")
        header, entries, _ = read_journal(rec.journal_path)
        end_s = ex.telemetry()[-2, 0]  # the last frame boundary before the end
        src = ForkSource(run="run", header=header, entries=entries, end_tick=ex.tick, ended=True,
                         telemetry=ex.telemetry(), listing=ex.listing, keyframes=ex.keyframes)
        bare = ForkSource(run="run", header=header, entries=entries, end_tick=ex.tick, ended=True)
        flown_min = ex.t_s / 60.0
        out = {"flown_s": ex.t_s, "fly_wall_s": fly_wall, "interval_s": args.interval,
               "keyframes": len(ex.keyframes), "keyframe_bytes": ex.keyframes.frames[-1].nbytes,
               "keyframe_bytes_per_min": ex.keyframes.nbytes / flown_min, "instants": {}}
        for name, t in (("start", 0.5), ("middle", round(ex.t_s / 2, 1)), ("end", end_s)):
            walls = []
            for _ in range(args.repeats):
                w0 = time.perf_counter()
                fk = fork(src, t)
                walls.append(time.perf_counter() - w0)
            w0 = time.perf_counter()
            fk0 = fork(bare, t)
            cold = time.perf_counter() - w0
            assert fk0.record["parent_state_sha256"] == fk.record["parent_state_sha256"]
            out["instants"][name] = {"t_s": t, "median_wall_s": statistics.median(walls), "max_wall_s": max(walls),
                                     "without_keyframes_wall_s": cold,
                                     "ratio_without_to_with": cold / statistics.median(walls)}
    print(f"nominal entry: {out['flown_s']:.0f} s flown in {fly_wall:.2f} s wall; {out['keyframes']} keyframes "
          f"every {args.interval:g} s, {out['keyframe_bytes']} bytes each, "
          f"{out['keyframe_bytes_per_min'] / 1024:.1f} KiB per minute of flight")
    for name, r in out["instants"].items():
        print(f"rewind to the {name:6s} (t = {r['t_s']:7.1f} s): median {r['median_wall_s'] * 1e3:7.1f} ms "
              f"(max {r['max_wall_s'] * 1e3:.1f}); from the journal's start {r['without_keyframes_wall_s'] * 1e3:8.1f} ms "
              f"({r['ratio_without_to_with']:.0f}x)")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
