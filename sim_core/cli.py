"""TRFCS re-entry simulator: command line (`python run_sim.py` in the checkout, `trfcs-sim` installed).

    python run_sim.py                      the real-time cockpit server (same as `serve`)
    python run_sim.py serve [--host 127.0.0.1] [--port 8000] [--viser-port 8080] [--no-browser]
                            [--token TOKEN | --token-file PATH] [--allowed-origin URL ...]
                            [--rate-limit 200] [--scenario nominal] [--runs-dir runs]
    python run_sim.py batch SCENARIO --out DIR
    python run_sim.py replay RUN_DIR/journal.jsonl --out DIR
    python run_sim.py branch RUN_DIR --at T [--events EVENTS.toml] --out DIR
    python run_sim.py sweep SPEC --out DIR [--workers N | --scheduler tcp://HOST:PORT] [--resume]
    python run_sim.py optimize SPEC --out DIR [--workers N | --scheduler tcp://HOST:PORT] [--trials N] [--resume]
    python run_sim.py report RUN_DIR | SWEEP_DIR | STUDY_DIR [--out DIR]
    python run_sim.py report --study NAME --out DIR
    python run_sim.py schema scenario|vehicle|trfcs|sweep|optimize   the JSON Schema of an input file kind
"""

from __future__ import annotations

import argparse
import os
import sys


def _batch(args):
    from sim_core.batch import record_batch
    from sim_core.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    if os.path.exists(args.out) and not os.path.isdir(args.out):  # refuse before flying, not after
        raise ValueError(f"--out: {args.out!r} exists and is not a folder")

    def refused(event, exc):
        for line in exc.messages:
            print(f"refused: events[{event['index']}] at t = {event['t_s']:g} s: {line}", file=sys.stderr)

    result = record_batch(scenario, args.out, on_refused=refused)
    s = result.summary
    print(f"{scenario.name}: {s['end_reason']} at t = {s['end_time_s']:.1f} s, {s['frames']} frames, "
          f"{s['times_real_time']:.0f}x real time -> {args.out}")
    return 0


def _replay(args):
    from sim_core.replay import ReplayMismatch, replay

    if not os.path.isfile(args.journal):
        raise ValueError(f"replay: no journal {args.journal!r}")
    if os.path.exists(args.out) and not os.path.isdir(args.out):
        raise ValueError(f"--out: {args.out!r} exists and is not a folder")
    try:
        r = replay(args.journal, args.out)
    except ReplayMismatch as exc:
        print(f"replay mismatch: {exc}", file=sys.stderr)
        return 1
    state = "complete" if r.complete else "incomplete"
    print(f"replay {state}: {r.entries} journal entries, {r.dumps_verified} DUMP state hashes verified, "
          f"{r.rows} rows, frame {r.frame}, tick {r.tick}, {r.wall_s:.2f} s wall -> {args.out}")
    if r.problem:
        print(f"note: {r.problem}")
    return 0


def _branch(args):
    from sim_core.branching import branch_run

    if not os.path.isdir(args.run_dir):
        raise ValueError(f"branch: no run folder {args.run_dir!r}")
    if os.path.exists(args.out) and not os.path.isdir(args.out):
        raise ValueError(f"--out: {args.out!r} exists and is not a folder")
    if os.path.abspath(args.out) == os.path.abspath(args.run_dir):
        raise ValueError("--out: the branch needs a folder of its own (the parent's is never written to)")

    def refused(event, exc):
        for line in exc.messages:
            print(f"refused: events[{event['index']}] at t = {event['t_s']:g} s: {line}", file=sys.stderr)

    from sim_core.replay import ReplayMismatch

    try:
        s = branch_run(args.run_dir, args.at, args.out, events_path=args.events, on_refused=refused)
    except ReplayMismatch as exc:  # the parent's journal does not re-fly to its own hashes
        print(f"branch: replay mismatch before the fork: {exc}", file=sys.stderr)
        return 1
    b = s["branch"]
    print(f"branch of {b['parent']} at t = {b['fork_t_s']:g} s (frame {b['fork_frame']}, tick {b['fork_tick']}): "
          f"{s['end_reason']} at t = {s['end_time_s']:.1f} s, {s['frames']} frames -> {args.out}")
    return 0


def _sweep(args):
    from sim_core.studies.sweep import load_spec, run_sweep

    spec = load_spec(args.spec)
    outcome = run_sweep(spec, args.out, workers=args.workers, scheduler=args.scheduler,
                        serial=args.serial, resume=True, progress=not args.no_progress)
    rate = outcome.ran / outcome.wall_s if outcome.wall_s > 0 else float("inf")
    print(f"{spec.name}: {outcome.ran} runs flown ({rate:.1f} runs/s), {outcome.skipped} already done, "
          f"{len(outcome.rows)} rows -> {outcome.out_dir / 'results.csv'}")
    return 0


def _optimize(args):
    from sim_core.studies.optimize import load_spec, run_study

    # a bad spec raises before anything is written: main() prints one `error: KEY: reason` line per problem
    spec = load_spec(args.spec)
    outcome = run_study(spec, args.out, workers=args.workers, scheduler=args.scheduler, serial=args.serial,
                        trials=args.trials, resume=args.resume, progress=not args.no_progress)
    b = outcome.best
    print(f"{spec.name}: {outcome.ran} trials flown, {outcome.done} done; best trial {b['trial']} objective "
          f"{float(b['objective']):.4g} ({'feasible' if int(b['feasible']) else 'infeasible'}) -> "
          f"{outcome.out_dir / 'best_trfcs.toml'}")
    return 0


def _report(args):
    from sim_core.studies.report import report_dir, report_study

    if args.study:
        out = report_study(args.study, args.out or os.path.join("runs", "studies", args.study))
    elif args.dir:
        out = report_dir(args.dir, args.out)
    else:
        raise ValueError("report: give RUN_DIR / SWEEP_DIR or --study NAME")
    print(f"report -> {out}")
    return 0


def _schema(args):
    import json

    from sim_core.schemas import json_schema

    print(json.dumps(json_schema(args.kind), indent=2))
    return 0


def _serve(args):
    from pathlib import Path

    from cockpit.server import ServerConfig, resolve_token, serve

    from sim_core.scenario import SCENARIOS_DIR

    if not (SCENARIOS_DIR / f"{args.scenario}.toml").is_file():
        raise ValueError(f"--scenario: no scenario {args.scenario!r} in assets/scenarios/")
    config = ServerConfig(host=args.host, port=args.port,
                          viser_port=None if args.viser_port is None or args.viser_port < 0 else args.viser_port,
                          token=resolve_token(args.token, args.token_file), scenario=args.scenario,
                          allowed_origins=tuple(args.allowed_origin), rate_limit_per_s=args.rate_limit,
                          runs_dir=None if args.no_record else Path(args.runs_dir), slice_ms=args.slice_ms,
                          test_hooks=args.test_hooks, **({"predictor": False} if args.no_predictor else {}))
    return serve(config, open_browser=not args.no_browser, log_level=args.log_level)


def _add_serve_args(p):
    p.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1: this machine only)")
    p.add_argument("--port", type=int, default=8000, help="HTTP / websocket port (8000)")
    p.add_argument("--viser-port", type=int, default=8080, help="3D view port (8080; -1: no 3D view)")
    p.add_argument("--no-browser", action="store_true", help="do not open the pilot page in a browser")
    p.add_argument("--no-predictor", action="store_true",
                   help="without the predictor display's background worker (as TRFCS_PREDICTOR=0)")
    p.add_argument("--token", default=None, help="the instructor token (default: generated with secrets; "
                   "visible in the process list: prefer --token-file or TRFCS_TOKEN)")
    p.add_argument("--token-file", default=None, metavar="PATH", help="read the instructor token from PATH's first line")
    p.add_argument("--allowed-origin", action="append", default=[], metavar="URL",
                   help="accept websockets from pages of this origin too (a reverse proxy: https://sim.example); repeatable")
    from cockpit.limits import DEFAULT_RATE_PER_S

    p.add_argument("--rate-limit", type=float, default=DEFAULT_RATE_PER_S, metavar="MSGS_PER_S",
                   help=f"messages a second one connection may send ({DEFAULT_RATE_PER_S:g}; past it they are "
                        "dropped; 0: no limit)")
    p.add_argument("--scenario", default="nominal", help="scenario name in assets/scenarios/ (nominal)")
    p.add_argument("--runs-dir", default="runs", help="where live sessions are recorded (runs/ in the current folder)")
    p.add_argument("--no-record", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("--slice-ms", type=float, default=12.5, help="pacing slice in ms of wall time (12.5)")
    p.add_argument("--log-level", default="warning", help="uvicorn log level (warning)")
    p.add_argument("--test-hooks", action="store_true", help=argparse.SUPPRESS)


def _add_executor_args(p):
    p.add_argument("--workers", type=int, default=None, help="process-pool size (all cores)")
    p.add_argument("--scheduler", default=None, help="run on a Dask distributed cluster at tcp://HOST:PORT")
    p.add_argument("--serial", action="store_true", help="fly in this process (debugging)")


def build_parser():
    parser = argparse.ArgumentParser(description=__doc__,  # prog: run_sim.py or trfcs-sim, as invoked
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="verb")
    batch = sub.add_parser("batch", help="fly a scenario headless, as fast as possible")
    batch.add_argument("scenario", help="a scenario TOML file, or the name of one in assets/scenarios/")
    batch.add_argument("--out", required=True,
                       help="output folder (journal.jsonl, telemetry.parquet, telemetry.csv, dump.txt, summary.json)")
    batch.set_defaults(func=_batch)
    rep = sub.add_parser("replay", help="re-fly a run from its journal, verifying the state hash at every DUMP")
    rep.add_argument("journal", help="a run folder's journal.jsonl")
    rep.add_argument("--out", required=True, help="output folder for the replay's own run folder")
    rep.set_defaults(func=_replay)
    br = sub.add_parser("branch", help="fork a recorded run at a simulated time and fly a what-if from there")
    br.add_argument("run_dir", help="a run folder (journal.jsonl)")
    br.add_argument("--at", type=float, required=True, metavar="T", help="the fork's simulated time, s")
    br.add_argument("--events", default=None, metavar="EVENTS.toml",
                    help="[[events]] (the scenario format's) played after the fork")
    br.add_argument("--out", required=True, help="the branch's run folder")
    br.set_defaults(func=_branch)
    sweep = sub.add_parser("sweep", help="fly a family of batch runs (footprint, grid, Monte Carlo) in parallel")
    sweep.add_argument("spec", help="a sweep spec TOML file, or the name of one in assets/sweeps/")
    sweep.add_argument("--out", required=True, help="output folder (results.csv, sweep.json, runs/)")
    _add_executor_args(sweep)
    sweep.add_argument("--resume", action="store_true",
                       help="continue DIR/results.csv, skipping finished run ids (automatic when it exists)")
    sweep.add_argument("--no-progress", action="store_true", help="no progress bar")
    sweep.set_defaults(func=_sweep)
    opt = sub.add_parser("optimize", help="tune the control-law file's parameters over cases flown in the full hybrid")
    opt.add_argument("spec", help="an optimization spec TOML file, or the name of one in assets/optimize/")
    opt.add_argument("--out", required=True, help="output folder (trials.csv, cases.csv, best_trfcs.toml, study.db)")
    _add_executor_args(opt)
    opt.add_argument("--trials", type=int, default=None, help="the budget in candidates (the spec's trials)")
    opt.add_argument("--resume", action="store_true", help="continue the study in DIR")
    opt.add_argument("--no-progress", action="store_true", help="no progress bar")
    opt.set_defaults(func=_optimize)
    report = sub.add_parser("report", help="figures and report.md of a batch or sweep folder, or a study")
    report.add_argument("dir", nargs="?", help="a batch output folder (telemetry.csv) or a sweep folder (results.csv)")
    report.add_argument("--out", default=None, help="where to write (the folder itself for RUN_DIR / SWEEP_DIR)")
    report.add_argument("--study", default=None,
                        help="howe_rk4_precision, howe_energy_constraint, computing_delay, footprint, betts, trfcs")
    report.set_defaults(func=_report)
    schema = sub.add_parser("schema", help="print the JSON Schema (Draft 2020-12) of an input file kind")
    schema.add_argument("kind", help="scenario, vehicle, trfcs (the control law; also control-law), sweep or "
                                     "optimize (an optimization study spec)")
    schema.set_defaults(func=_schema)
    serve = sub.add_parser("serve", help="the real-time cockpit server (the default verb)")
    _add_serve_args(serve)
    serve.set_defaults(func=_serve)
    return parser


# the optional packages a verb may need (pyproject.toml's extras): without one, the verb says in
# one line which extra to install
EXTRAS = {"optuna": "optimize", "dask": "dask", "distributed": "dask", "pandas": "client", "jsbsim": "bench"}


def main(argv=None):
    parser = build_parser()
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or argv[0].startswith("-") and argv[0] not in ("-h", "--help"):
        argv = ["serve", *argv]  # no verb: the cockpit server
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except ModuleNotFoundError as exc:
        extra = EXTRAS.get((exc.name or "").split(".")[0])
        if extra is None:
            raise
        print(f"error: {argv[0]}: needs {exc.name}, which is not installed: pip install 'trfcs-sim[{extra}]' "
              f"(in the checkout: pip install -e '.[{extra}]')", file=sys.stderr)
        return 2
    except ValueError as exc:  # ScenarioError and the loaders' errors: one clear line per problem
        for line in str(exc).splitlines():
            print(f"error: {line}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
