"""Optimization study over the control-law file's parameters, flying the full hybrid (issue 11):
the 1965 study's use of the hybrid computer's speed, with a well-kept optimizer (optuna).

A spec (TOML, assets/optimize/) names

- ``trfcs``: the control-law file the candidates start from (a name in assets/ or a path);
- ``[parameters]``: control-law keys with bounds, ``"pitch.k_alpha_tdot_deg_per_R_s" = {low, high}``,
  an element of a schedule list as ``"pitch.schedule.alpha_max[7]"``, or the whole list moved by
  one offset as ``"pitch.schedule.alpha_min[+]"``;
- ``[cases]``: a ``base`` scenario and a ``grid`` or ``monte_carlo`` table, exactly as a sweep's
  (sim_core/studies/sweep.py builds and validates them), flown as hybrid runs;
- ``[objective]``: ``stat`` and ``metric`` (sim_core/studies/entry_claims.py), the number to minimize;
- ``[constraints]``: ``"STAT.METRIC" = {max = X}`` or ``{min = X}``, the claims as numbers; a
  candidate's violations (each divided by its ``scale``, default the bound's magnitude) are added
  to the objective times ``penalty``, so an infeasible candidate ranks behind every feasible one;
- ``trials`` (the budget), ``seed``, ``sampler`` ("tpe" or "cmaes"), ``penalty``.

STAT is one of max, min, mean, spread ((max - min)/mean) or p99 over the cases. Metric
``ts_ratio_fixed`` is a case's peak Ts over the fixed alpha = 35 deg entry's from the same state,
defined where that entry skips (the seed's claim compares them there): those reference flights are
made once per study.

Each trial writes its candidate to DIR/candidates/trial_NNNN.toml, flies the cases (in parallel:
``fly_cases``, the one place that chooses the executor), and appends its row to DIR/trials.csv
and its cases to DIR/cases.csv. The sampler is re-seeded before every trial from the study's
seed and the number of trials done, so the same spec and seed give the same trials, and an
interrupted study resumed (optuna's SQLite storage, DIR/study.db) continues as an uninterrupted
one would have.
"""

from __future__ import annotations

import copy
import csv
import math
import os
import re
import time
import tomllib
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from sim_core.machine import load_trfcs, trfcs_path
from sim_core.scenario import ASSETS_DIR, naming_file
from sim_core.schemas.base import validate
from sim_core.schemas.optimize import METRICS, SAMPLERS, STATS, OptimizeFile  # noqa: F401 (public here too)
from sim_core.studies import entry_claims
from sim_core.studies.sweep import SweepError
from sim_core.studies.sweep import spec_from_dict as sweep_spec_from_dict
from sim_core.tables import read_csv

OPTIMIZE_DIR = ASSETS_DIR / "optimize"
# the fixed entry "skips" when it climbs more than this after its first pull-out (the bound)
SKIP_FT = 1000.0


class OptimizeError(ValueError):
    """A spec that cannot be run: one ``KEY: reason`` line per problem."""

    def __init__(self, problems):
        self.problems = list(problems)
        super().__init__("\n".join(self.problems))


@dataclass
class Parameter:
    key: str  # as written in the spec
    path: tuple  # section path and key in the control-law file
    index: object  # None, an int (one list element) or "+" (the whole list offset)
    low: float
    high: float

    @property
    def column(self):
        return self.key


@dataclass
class OptimizeSpec:
    name: str
    trfcs_path: Path
    trfcs_text: str
    seed: int
    trials: int
    sampler: str
    penalty: float
    parameters: list
    case_docs: list  # the cases' scenario documents (validated), without [control] trfcs set
    case_inputs: list  # per case, the swept keys' values
    objective: tuple  # (stat, metric)
    constraints: list = field(default_factory=list)  # (stat, metric, "max"|"min", bound, scale)

    def needs_fixed_reference(self):
        return self.objective[1] == "ts_ratio_fixed" or any(c[1] == "ts_ratio_fixed" for c in self.constraints)


# ------------------------------------------------------------------------------------------------
# The control-law file: reading a key, and writing a candidate with its comments kept
# ------------------------------------------------------------------------------------------------

def _lookup(doc, path):
    node = doc
    for part in path:
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


def _fmt(value):
    return repr(float(value)) if not isinstance(value, list) else "[" + ", ".join(_fmt(v) for v in value) + "]"


def apply_parameters(text: str, values: dict, parameters: list) -> str:
    """The control-law file's text with each parameter's value put in place (comments and layout
    kept: each key's line is rewritten, nothing else)."""
    doc = tomllib.loads(text)
    lines = text.splitlines(keepends=True)
    for p in parameters:
        value = values[p.key]
        current = _lookup(doc, p.path)
        if p.index is None:
            new = float(value)
        elif p.index == "+":
            new = [round(float(v) + float(value), 9) for v in current]
        else:
            new = list(current)
            new[p.index] = float(value)
        _set_in(doc, p.path, new)
        section, key = ".".join(p.path[:-1]), p.path[-1]
        lines = _rewrite_line(lines, section, key, _lookup(doc, p.path))
    out = "".join(lines)
    written = tomllib.loads(out)  # what flies must be what was asked: read the file back
    for p in parameters:
        if _lookup(written, p.path) != _lookup(doc, p.path):
            raise OptimizeError([f"{'.'.join(p.path)}: the candidate file did not take the value"])
    return out


def _set_in(doc, path, value):
    node = doc
    for part in path[:-1]:
        node = node[part]
    node[path[-1]] = value


def _rewrite_line(lines, section, key, value):
    current = ""
    pattern = re.compile(rf"^([ \t]*{re.escape(key)}[ \t]*=[ \t]*)([^#\n]*?)([ \t]*(#.*)?)(\r?\n)?$")
    for i, line in enumerate(lines):
        head = re.match(r"^\s*\[([^\]]+)\]", line)
        if head:
            current = head.group(1).strip()
            continue
        if current == section:
            m = pattern.match(line)
            if m:
                comment = f"  {m.group(4)}" if m.group(4) else ""
                lines[i] = f"{m.group(1)}{_fmt(value)}{comment}{m.group(5) or ''}"
                return lines
    raise OptimizeError([f"{section}.{key}: not found as one line in the control-law file"])


# ------------------------------------------------------------------------------------------------
# Spec parsing: every problem listed, nothing written
# ------------------------------------------------------------------------------------------------

def spec_from_dict(doc: dict, name="optimize", spec_dir: Path | None = None) -> OptimizeSpec:
    """Parse and check a spec: its schema (sim_core/schemas/optimize.py) first, then what needs
    the control-law file and the cases' scenarios; every problem listed, nothing written."""
    if not isinstance(doc, dict):
        raise OptimizeError(["spec: must be a TOML table"])
    f, problems = validate(OptimizeFile, doc)
    # the control-law file (looked for even when the schema refuses, so both are said at once)
    trfcs_name = doc.get("trfcs", "trfcs")
    law, text = None, ""
    if isinstance(trfcs_name, str):
        path = trfcs_path(trfcs_name)
        if not path.is_absolute() and spec_dir is not None and (spec_dir / path).is_file() and trfcs_name.endswith(".toml"):
            path = spec_dir / path
        if not path.is_file():
            problems.append(f"trfcs: no control-law file {trfcs_name!r} (a name in assets/ or a .toml path)")
        else:
            text = path.read_text()
            try:
                law = tomllib.loads(text)
            except tomllib.TOMLDecodeError as exc:
                problems.append(f"trfcs: {path.name} is not valid TOML: {exc}")
            else:
                try:  # the design itself must pass the control-law schema, or no candidate would fly
                    load_trfcs(str(path.resolve()))
                except ValueError as exc:
                    problems += [f"trfcs: {line}" for line in str(exc).splitlines()]
    if f is None:
        raise OptimizeError(problems)
    # parameters: each a number, or a list, of the control-law file
    parameters = []
    for key, bounds in f.parameters.items():
        where = f"parameters.\"{key}\""
        dotted, _, index = key.partition("[")
        index = index.rstrip("]") or None
        ppath = tuple(dotted.split("."))
        if law is not None:
            current = _lookup(law, ppath)
            if current is None:
                problems.append(f"{where}: no key {dotted!r} in {path.name}")
                continue
            if index is None and not _number(current):
                problems.append(f"{where}: {dotted} is not a number in {path.name} (use [i] or [+] for a list)")
                continue
            if index is not None:
                if not isinstance(current, list):
                    problems.append(f"{where}: {dotted} is not a list in {path.name}")
                    continue
                if index != "+" and int(index) >= len(current):
                    problems.append(f"{where}: index {index} past the list's {len(current)} values")
                    continue
        parameters.append(Parameter(key, ppath, None if index is None else ("+" if index == "+" else int(index)),
                                    float(bounds.low), float(bounds.high)))
    objective = tuple(f.objective.minimize.split("."))
    constraints = []
    for key, bound in (f.constraints or {}).items():
        kind = "max" if bound.max is not None else "min"
        value = getattr(bound, kind)
        scale = bound.scale if bound.scale is not None else (abs(value) or 1.0)
        stat, metric = key.split(".")
        constraints.append((stat, metric, kind, float(value), float(scale)))
    # the cases: a sweep spec's grid or Monte Carlo, flown as hybrid runs
    case_docs, case_inputs = [], []
    cases = doc["cases"]
    family = next(k for k in ("grid", "monte_carlo", "states") if getattr(f.cases, k) is not None)
    sweep_doc = {"title": f"{doc.get('title', name)}_case", "base": cases["base"], "kind": family,
                 "model": "hybrid", family: cases[family]}
    try:
        sweep = sweep_spec_from_dict(sweep_doc, name=name, spec_dir=spec_dir)
    except SweepError as exc:
        for line in str(exc).splitlines():
            problems.append(f"cases.{line}")
    else:
        case_docs = [r.doc for r in sweep.runs]
        case_inputs = [r.inputs for r in sweep.runs]
        for d in case_docs:
            if d.get("control", {}).get("mode", "auto") != "auto":
                problems.append("cases.base: the base scenario must fly the automatic TRFCS (control.mode auto)")
                break
    if problems:
        raise OptimizeError(problems)
    return OptimizeSpec(name=str(f.title or name), trfcs_path=path, trfcs_text=text, seed=f.seed,
                        trials=f.trials, sampler=f.sampler or "tpe", penalty=float(1000.0 if f.penalty is None else f.penalty),
                        parameters=parameters, case_docs=case_docs, case_inputs=case_inputs, objective=objective,
                        constraints=constraints)


def _number(x):
    return not isinstance(x, bool) and isinstance(x, (int, float)) and math.isfinite(x)


def resolve_spec_path(path_or_name) -> Path:
    p = Path(path_or_name)
    if p.is_file():
        return p
    q = OPTIMIZE_DIR / f"{path_or_name}.toml"
    if q.is_file():
        return q
    raise OptimizeError([f"spec: no optimization spec {str(path_or_name)!r} (a file, or a name in assets/optimize/)"])


def load_spec(path_or_name) -> OptimizeSpec:
    path = resolve_spec_path(path_or_name)
    try:
        doc = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise OptimizeError([f"optimization spec {path.name}: not valid TOML: {exc}"]) from None
    try:
        return spec_from_dict(doc, name=path.stem, spec_dir=path.parent)
    except OptimizeError as exc:
        raise OptimizeError(naming_file(exc.problems, "optimization spec", path)) from None


# ------------------------------------------------------------------------------------------------
# Flying a candidate's cases: the one executor function
# ------------------------------------------------------------------------------------------------

class CaseExecutor:
    """Flies a list of scenario documents and returns their claims' figures, in order: in a
    process pool kept for the whole study (default) or on an existing Dask cluster. The cases
    are split into one chunk per worker, whose hybrid runs fly together in hybrid fans
    (entry_claims.fly_metrics_many: the same figures as one by one, several times faster)."""

    def __init__(self, workers=None, scheduler=None, serial=False):
        self.workers, self.scheduler, self.serial = workers, scheduler, serial
        self._pool = self._client = None

    def fly_cases(self, docs):
        if self.serial:
            return entry_claims.fly_metrics_many(docs)
        if self.scheduler is not None:
            if self._client is None:
                Client = self.require_dask().Client
                self._client = self.scheduler if not isinstance(self.scheduler, str) else Client(self.scheduler)
            chunks = split_cases(docs, sum(self._client.nthreads().values()))
            futures = self._client.map(entry_claims.fly_metrics_many, chunks, pure=False)
            return [m for chunk in self._client.gather(futures) for m in chunk]
        if self._pool is None:
            self._pool = ProcessPoolExecutor(max_workers=self.workers)
        chunks = split_cases(docs, self.workers or os.cpu_count())
        return [m for chunk in self._pool.map(entry_claims.fly_metrics_many, chunks) for m in chunk]

    @staticmethod
    def require_dask():
        """dask.distributed, or an OptimizeError saying which extra to install (asked before the
        study writes anything)."""
        try:
            import dask.distributed
        except ImportError:
            raise OptimizeError(["--scheduler: dask.distributed is not installed (pip install '.[dask]')"]) from None
        return dask.distributed

    def close(self):
        if self._pool is not None:
            self._pool.shutdown()
        if self._client is not None and isinstance(self.scheduler, str):
            self._client.close()


def split_cases(docs, workers):
    """docs in at most ``workers`` consecutive chunks of sizes differing by at most one: each
    worker flies one hybrid fan (a fan's cost per run falls with its width)."""
    k = max(1, min(len(docs), int(workers or 1)))
    size, extra = divmod(len(docs), k)
    chunks, start = [], 0
    for i in range(k):
        end = start + size + (1 if i < extra else 0)
        chunks.append(list(docs[start:end]))
        start = end
    return [c for c in chunks if c]


# ------------------------------------------------------------------------------------------------
# Scoring
# ------------------------------------------------------------------------------------------------

def _stat(stat, values):
    v = np.asarray([x for x in values if x is not None and not math.isnan(x)], dtype=float)
    if len(v) == 0:
        return 0.0 if stat != "spread" else 0.0
    if stat == "max":
        return float(v.max())
    if stat == "min":
        return float(v.min())
    if stat == "mean":
        return float(v.mean())
    if stat == "p99":
        return float(np.percentile(v, 99))
    return entry_claims.spread(v)


def case_values(metrics, fixed=None):
    """A case's figures with the derived ones (ts_ratio_fixed where the fixed entry skips,
    not_ended: 1 if the entry did not reach its end-of-entry speed)."""
    out = dict(metrics)
    out["not_ended"] = 0.0 if metrics["end_reason"] == "end_of_entry_velocity" else 1.0
    out["ts_ratio_fixed"] = float("nan")
    if fixed is not None and fixed["rise_ft"] > SKIP_FT:
        out["ts_ratio_fixed"] = metrics["peak_Ts_R"] / fixed["peak_Ts_R"]
    return out


def score(spec: OptimizeSpec, cases):
    """(objective, penalized value, {constraint column: value}, feasible) of a candidate's cases."""
    objective = _stat(spec.objective[0], [c[spec.objective[1]] for c in cases])
    columns, violation = {}, 0.0
    for stat, metric, kind, bound, scale in spec.constraints:
        value = _stat(stat, [c[metric] for c in cases])
        columns[f"{stat}.{metric}"] = value
        excess = value - bound if kind == "max" else bound - value
        violation += max(0.0, excess) / scale
    return objective, objective + spec.penalty * violation, columns, violation == 0.0


# ------------------------------------------------------------------------------------------------
# The study
# ------------------------------------------------------------------------------------------------

def _sampler(spec, n_done):
    import optuna

    seed = (spec.seed * 1_000_003 + n_done) % (2 ** 31)
    if spec.sampler == "cmaes":
        return optuna.samplers.CmaEsSampler(seed=seed, warn_independent_sampling=False)
    return optuna.samplers.TPESampler(seed=seed, n_startup_trials=min(8, max(2, spec.trials // 3)))


def design_values(spec):
    """The parameters' values in the design file (0 for a whole-list offset), or None if one
    lies outside its bounds."""
    law = tomllib.loads(spec.trfcs_text)
    out = {}
    for p in spec.parameters:
        current = _lookup(law, p.path)
        value = 0.0 if p.index == "+" else float(current if p.index is None else current[p.index])
        if not p.low <= value <= p.high:
            return None
        out[p.key] = value
    return out


def _docs_for(spec, law_path):
    docs = []
    for d in spec.case_docs:
        doc = copy.deepcopy(d)
        doc.setdefault("control", {})["trfcs"] = str(law_path)
        docs.append(doc)
    return docs


def _fixed_docs(spec):
    docs = []
    for d in spec.case_docs:
        doc = copy.deepcopy(d)
        doc["control"] = {"mode": "fixed", "alpha_deg": 35.0, "bank_deg": 0.0}
        docs.append(doc)
    return docs


def _write_csv(path, columns, rows):
    tmp = path.with_suffix(".tmp")
    with tmp.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=columns, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow(r)
    tmp.replace(path)


def read_rows(path):
    """The rows of a study CSV (trials.csv, cases.csv) as dicts of the cells as written (a resumed
    study writes them back as they are); none when it is not there yet. A malformed row is an
    error naming its line, never dropped (sim_core.tables)."""
    if not path.is_file():
        return []
    return read_csv(path, as_text=True).rows()


def trial_columns(spec):
    return (["trial"] + [p.column for p in spec.parameters] + ["objective", "value", "feasible"]
            + [f"{c[0]}.{c[1]}" for c in spec.constraints] + ["wall_s"])


CASE_COLUMNS = ("trial", "case") + ("end_reason",) + tuple(m for m in METRICS if m != "not_ended")


@dataclass
class StudyOutcome:
    out_dir: Path
    ran: int
    done: int
    best: dict
    wall_s: float


def run_study(spec: OptimizeSpec, out_dir, *, workers=None, scheduler=None, serial=False, trials=None, resume=False,
              progress=True) -> StudyOutcome:
    """Run (or resume) the study to its budget (``trials`` overrides the spec's)."""
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    out = Path(out_dir)
    budget = trials if trials is not None else spec.trials
    if isinstance(budget, bool) or not isinstance(budget, int) or budget < 1:
        raise OptimizeError([f"--trials: must be a whole number >= 1 (got {budget!r})"])
    db = out / "study.db"
    if out.exists() and not out.is_dir():
        raise OptimizeError([f"--out: {str(out)!r} exists and is not a folder"])
    if db.exists() and not resume:
        raise OptimizeError([f"--out: {str(out)!r} holds a study already; give --resume to continue it"])
    if scheduler is not None and not serial:
        CaseExecutor.require_dask()
    out.mkdir(parents=True, exist_ok=True)
    (out / "candidates").mkdir(exist_ok=True)
    (out / "spec.toml").write_text(_spec_echo(spec))
    storage = f"sqlite:///{db}"
    study = optuna.create_study(study_name=spec.name, storage=storage, direction="minimize", load_if_exists=True)
    # a trial that was flying when the study was interrupted is flown again
    for t in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.RUNNING,)):
        study._storage.set_trial_state_values(t._trial_id, optuna.trial.TrialState.FAIL)
    executor = CaseExecutor(workers=workers, scheduler=scheduler, serial=serial)
    trials_path, cases_path = out / "trials.csv", out / "cases.csv"
    rows = read_rows(trials_path)
    case_rows = read_rows(cases_path)
    complete = [t for t in study.get_trials(deepcopy=False) if t.state == optuna.trial.TrialState.COMPLETE]
    # keep the csv files to the trials the storage holds as complete (an interrupt between the two)
    done_ids = {str(t.user_attrs["index"]) for t in complete}
    rows = [r for r in rows if r["trial"] in done_ids]
    case_rows = [r for r in case_rows if r["trial"] in done_ids or r["trial"] in ("baseline", "fixed35")]
    wall0 = time.perf_counter()
    try:
        fixed = None
        if spec.needs_fixed_reference():
            if any(r["trial"] == "fixed35" for r in case_rows):
                fixed = [_case_from_row(r) for r in case_rows if r["trial"] == "fixed35"]
            else:
                fixed = executor.fly_cases(_fixed_docs(spec))
                case_rows += [_case_row("fixed35", i, c) for i, c in enumerate(fixed)]
        if not any(r["trial"] == "baseline" for r in case_rows):
            base = executor.fly_cases(_docs_for(spec, spec.trfcs_path))
            base = [case_values(c, fixed[i] if fixed else None) for i, c in enumerate(base)]
            case_rows += [_case_row("baseline", i, c) for i, c in enumerate(base)]
            objective, value, cons, feasible = score(spec, base)
            (out / "baseline.txt").write_text(
                f"objective {objective:.6g}\nvalue {value:.6g}\nfeasible {feasible}\n"
                + "".join(f"{k} {v:.6g}\n" for k, v in cons.items()))
        _write_csv(cases_path, CASE_COLUMNS, case_rows)
        bar = None
        if progress:
            from tqdm import tqdm
            bar = tqdm(total=budget, initial=min(len(complete), budget), desc=spec.name, unit="trial")
        ran = 0
        start = design_values(spec)
        if not complete and start is not None and not study.get_trials(deepcopy=False):
            # trial 0 is the current design itself (when it lies inside the bounds): the study
            # starts from what flies today, and the best it reports is never worse than that
            study.enqueue_trial(start)
        while len(complete) < budget:
            index = len(complete)
            study.sampler = _sampler(spec, index)
            trial = study.ask()
            # 5 significant digits: the candidate file stays readable, and what flies is what it says
            values = {p.key: float(f"{trial.suggest_float(p.key, p.low, p.high):.5g}") for p in spec.parameters}
            text = apply_parameters(spec.trfcs_text, values, spec.parameters)
            law = out / "candidates" / f"trial_{index:04d}.toml"
            law.write_text(text)
            t0 = time.perf_counter()
            cases = executor.fly_cases(_docs_for(spec, law.resolve()))
            cases = [case_values(c, fixed[i] if fixed else None) for i, c in enumerate(cases)]
            wall = time.perf_counter() - t0
            objective, value, cons, feasible = score(spec, cases)
            trial.set_user_attr("index", index)
            row = {"trial": index, **values, "objective": objective, "value": value, "feasible": int(feasible),
                   **cons, "wall_s": round(wall, 3)}
            rows.append(row)
            case_rows += [_case_row(index, i, c) for i, c in enumerate(cases)]
            _write_csv(trials_path, trial_columns(spec), rows)
            _write_csv(cases_path, CASE_COLUMNS, case_rows)
            study.tell(trial, value)
            complete.append(trial)
            ran += 1
            if bar is not None:
                bar.update(1)
                bar.set_postfix(best=f"{min(float(r['value']) for r in rows):.4g}")
        if bar is not None:
            bar.close()
    finally:
        executor.close()
    _write_csv(trials_path, trial_columns(spec), rows)
    best = min(rows, key=lambda r: (float(r["value"]), int(r["trial"])))
    best_values = {p.key: float(best[p.key]) for p in spec.parameters}
    best_text = apply_parameters(spec.trfcs_text, best_values, spec.parameters)
    header = (f"# best candidate of optimization study {spec.name!r} (trial {best['trial']}, objective "
              f"{float(best['objective']):.6g}, feasible {bool(int(best['feasible']))}), from {spec.trfcs_path.name}\n")
    (out / "best_trfcs.toml").write_text(header + best_text)
    return StudyOutcome(out, ran, len(rows), best, time.perf_counter() - wall0)


def _case_row(trial, case, c):
    return {"trial": trial, "case": case, **{k: c.get(k) for k in CASE_COLUMNS[2:]}}


def _case_from_row(r):
    out = {}
    for k in CASE_COLUMNS[2:]:
        v = r.get(k)
        out[k] = v if k == "end_reason" else (float(v) if v not in (None, "") else float("nan"))
    return out


def _spec_echo(spec):
    lines = [f"# the study as parsed: {spec.name}", f"trfcs = {str(spec.trfcs_path)!r}", f"seed = {spec.seed}",
             f"sampler = {spec.sampler!r}", f"cases = {len(spec.case_docs)}",
             f"objective = {'.'.join(spec.objective)!r}"]
    lines += [f"# parameter {p.key}: {p.low:g} .. {p.high:g}" for p in spec.parameters]
    lines += [f"# constraint {s}.{m} {k} {b:g}" for s, m, k, b, _ in spec.constraints]
    return "\n".join(lines) + "\n"
