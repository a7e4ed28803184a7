"""The optimization study (run_sim.py optimize, sim_core/studies/optimize.py): a bad spec refuses
with one line per problem and writes nothing; a candidate file is the design with only the
parameters changed; the same seed gives the same trials, and an interrupted study resumed gives
the trials an uninterrupted one does."""

import csv
import tomllib
from pathlib import Path

import pytest

import run_sim
from sim_core.machine import load_trfcs
from sim_core.scenario import resolve_scenario_path
from sim_core.studies import optimize as O

ROOT = Path(__file__).resolve().parents[2]


def _short_base(tmp_path):
    # the nominal entry cut at 120 s (before the pull-out): a case flies in a fraction of a second,
    # enough to test the study's bookkeeping; the claims are tested on full entries elsewhere
    text = resolve_scenario_path("nominal").read_text().replace("tf_s = 4000.0", "tf_s = 120.0")
    assert "tf_s = 120.0" in text
    path = tmp_path / "short.toml"
    path.write_text(text)
    return path


def _spec_text(base, trials=3, seed=5, extra=""):
    return f"""
title = "t"
trfcs = "trfcs"
seed = {seed}
trials = {trials}
[parameters]
"pitch.k_alpha_tdot_deg_per_R_s" = {{ low = 0.15, high = 0.45 }}
"pitch.schedule.alpha_max[+]" = {{ low = -10.0, high = 2.0 }}
"jets.pitch_qbar_max_psf" = {{ low = 5.0, high = 60.0 }}
[cases]
base = "{base}"
[cases.grid]
"initial.flight_path_deg" = [-1.2, -1.6]
[objective]
minimize = "max.peak_Ts_R"
[constraints]
"max.alpha_max_deg" = {{ max = 58.5 }}
{extra}"""


def test_a_bad_spec_lists_every_problem_and_writes_nothing(tmp_path, capsys):
    spec = tmp_path / "bad.toml"
    spec.write_text("""
title = "bad"
trfcs = "no_such_law"
seed = -1
trials = 0
sampler = "grid"
colour = "red"
[parameters]
"pitch.k_alpha_tdot_deg_per_R_s" = { low = 0.4, high = 0.1 }
[cases]
base = "nominal"
[cases.grid]
"initial.flight_path_deg" = []
[objective]
minimize = "median.miss_nm"
[constraints]
"max.nonsense" = { max = 1.0 }
""")
    out = tmp_path / "out"
    assert run_sim.main(["optimize", str(spec), "--out", str(out), "--serial"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    keys = [line.split(": ")[2] for line in err]
    assert all(line.startswith("error: optimization spec bad.toml: ") for line in err), err
    for key in ("trfcs", "seed", "trials", "sampler", "colour", 'parameters."pitch.k_alpha_tdot_deg_per_R_s"',
                "objective.minimize", 'constraints."max.nonsense"'):
        assert key in keys, (key, err)
    assert any(k.startswith("cases.") for k in keys), err
    assert not out.exists()


def test_an_unknown_control_law_key_is_named(tmp_path):
    spec = O.spec_from_dict(tomllib.loads(_spec_text(_short_base(tmp_path))))  # a good one parses
    assert len(spec.case_docs) == 2 and [p.index for p in spec.parameters] == [None, "+", None]
    doc = tomllib.loads(_spec_text(_short_base(tmp_path)))
    doc["parameters"]["pitch.no_such_gain"] = {"low": 0.0, "high": 1.0}
    doc["parameters"]["pitch.schedule.alpha_max[12]"] = {"low": 0.0, "high": 1.0}
    with pytest.raises(O.OptimizeError) as exc:
        O.spec_from_dict(doc)
    assert [p.split(":")[0] for p in exc.value.problems] == ['parameters."pitch.no_such_gain"',
                                                             'parameters."pitch.schedule.alpha_max[12]"']


def test_cases_may_be_a_list_of_states(tmp_path):
    text = _spec_text(_short_base(tmp_path)).replace(
        '[cases.grid]\n"initial.flight_path_deg" = [-1.2, -1.6]',
        '[[cases.states]]\n[[cases.states]]\n"initial.flight_path_deg" = -1.8\n"initial.velocity_fps" = 24450.0\n'
        '[[cases.states]]\n"dispersion.cl_scale" = 0.9')
    spec = O.spec_from_dict(tomllib.loads(text))
    assert [d["initial"]["flight_path_deg"] for d in spec.case_docs] == [-1.2, -1.8, -1.2]
    assert [d["initial"]["velocity_fps"] for d in spec.case_docs] == [24000.0, 24450.0, 24000.0]
    assert spec.case_docs[2]["dispersion"]["cl_scale"] == 0.9
    assert spec.case_inputs[1] == {"initial.flight_path_deg": -1.8, "initial.velocity_fps": 24450.0, "dispersion.cl_scale": 1.0}
    both = text.replace("[[cases.states]]\n[[cases.states]]", '[cases.grid]\n"initial.flight_path_deg" = [-1.2]\n[[cases.states]]', 1)
    with pytest.raises(O.OptimizeError, match=r"exactly one of \[cases.grid\], \[cases.monte_carlo\] or \[\[cases.states\]\]"):
        O.spec_from_dict(tomllib.loads(both))


def test_a_candidate_file_is_the_design_with_the_parameters_changed(tmp_path):
    spec = O.spec_from_dict(tomllib.loads(_spec_text(_short_base(tmp_path))))
    values = {"pitch.k_alpha_tdot_deg_per_R_s": 0.3, "pitch.schedule.alpha_max[+]": -4.0,
              "jets.pitch_qbar_max_psf": 25.0}
    text = O.apply_parameters(spec.trfcs_text, values, spec.parameters)
    design, cand = tomllib.loads(spec.trfcs_text), tomllib.loads(text)
    assert cand["pitch"]["k_alpha_tdot_deg_per_R_s"] == 0.3
    assert cand["jets"]["pitch_qbar_max_psf"] == 25.0
    assert cand["pitch"]["schedule"]["alpha_max"] == pytest.approx([a - 4.0 for a in design["pitch"]["schedule"]["alpha_max"]])
    # everything else as it was, comments included
    cand["pitch"]["k_alpha_tdot_deg_per_R_s"] = design["pitch"]["k_alpha_tdot_deg_per_R_s"]
    cand["jets"]["pitch_qbar_max_psf"] = design["jets"]["pitch_qbar_max_psf"]
    cand["pitch"]["schedule"]["alpha_max"] = design["pitch"]["schedule"]["alpha_max"]
    assert cand == design
    assert text.count("#") == spec.trfcs_text.count("#")
    path = tmp_path / "cand.toml"
    path.write_text(text)
    load_trfcs(str(path))  # the machine's loader takes it


def _trials(path):
    with open(path, newline="") as fh:
        return [{k: v for k, v in r.items() if k != "wall_s"} for r in csv.DictReader(fh)]


def test_same_seed_same_trials_and_a_resumed_study_continues_as_an_uninterrupted_one(tmp_path):
    base = _short_base(tmp_path)
    spec_path = tmp_path / "s.toml"
    spec_path.write_text(_spec_text(base, trials=4))
    a, b, c = tmp_path / "a", tmp_path / "b", tmp_path / "c"
    assert run_sim.main(["optimize", str(spec_path), "--out", str(a), "--serial", "--no-progress"]) == 0
    assert run_sim.main(["optimize", str(spec_path), "--out", str(b), "--serial", "--no-progress"]) == 0
    ta = _trials(a / "trials.csv")
    assert len(ta) == 4 and ta == _trials(b / "trials.csv")
    # the budget cut short (as by an interrupt after two trials), then resumed to the full budget
    assert run_sim.main(["optimize", str(spec_path), "--out", str(c), "--serial", "--no-progress", "--trials", "2"]) == 0
    assert len(_trials(c / "trials.csv")) == 2
    assert run_sim.main(["optimize", str(spec_path), "--out", str(c), "--serial", "--no-progress"]) == 2  # no --resume
    assert run_sim.main(["optimize", str(spec_path), "--out", str(c), "--serial", "--no-progress", "--resume"]) == 0
    assert _trials(c / "trials.csv") == ta
    # the best candidate's file is a control-law file a scenario can name by path
    best = min(ta, key=lambda r: float(r["value"]))
    law = tomllib.loads((a / "best_trfcs.toml").read_text())
    assert law["jets"]["pitch_qbar_max_psf"] == float(best["jets.pitch_qbar_max_psf"])
    load_trfcs(str(a / "best_trfcs.toml"))
    # the penalized value is the objective plus the penalty times the normalized violation
    for r in ta:
        excess = max(0.0, float(r["max.alpha_max_deg"]) - 58.5) / 58.5
        assert float(r["value"]) == pytest.approx(float(r["objective"]) + 1000.0 * excess)
        assert int(r["feasible"]) == (excess == 0.0)
    # trial 0 is the design itself: its cases are the baseline's
    design = tomllib.loads((ROOT / "assets" / "trfcs.toml").read_text())
    assert float(ta[0]["pitch.k_alpha_tdot_deg_per_R_s"]) == design["pitch"]["k_alpha_tdot_deg_per_R_s"]
    assert float(ta[0]["pitch.schedule.alpha_max[+]"]) == 0.0
    with open(a / "cases.csv", newline="") as fh:
        cases = list(csv.DictReader(fh))
    assert ([r["peak_Ts_R"] for r in cases if r["trial"] == "0"]
            == [r["peak_Ts_R"] for r in cases if r["trial"] == "baseline"])
    assert run_sim.main(["report", str(a)]) == 0
    assert (a / "convergence.png").stat().st_size > 0 and "best trial" in (a / "report.md").read_text()


def test_a_trials_row_flown_through_the_hybrid_fan_equals_its_cases_flown_one_by_one(tmp_path, monkeypatch):
    """The study flies a candidate's cases together in a hybrid fan (entry_claims.fly_metrics_many);
    its trial row and case rows are the figures run_batch gives flying each case alone, to the
    bit (the fan's telemetry rows are run_batch's rows: tests/test_hybrid_fan.py)."""
    from sim_core import hybrid_fan
    from sim_core.studies import entry_claims

    fans = []
    fly = hybrid_fan.fly_hybrid_fan
    monkeypatch.setattr(hybrid_fan, "fly_hybrid_fan", lambda runs, **kw: fans.append(len(runs)) or fly(runs, **kw))
    spec_path = tmp_path / "s.toml"
    spec_path.write_text(_spec_text(_short_base(tmp_path), trials=2))
    out = tmp_path / "out"
    assert run_sim.main(["optimize", str(spec_path), "--out", str(out), "--serial", "--no-progress"]) == 0
    assert fans == [2, 2, 2]  # the baseline and the two trials, each case pair one fan
    spec = O.load_spec(spec_path)
    row = _trials(out / "trials.csv")[1]
    with open(out / "cases.csv", newline="") as fh:
        case_rows = [r for r in csv.DictReader(fh) if r["trial"] == "1"]
    law = (out / "candidates" / "trial_0001.toml").resolve()
    alone = [O.case_values(entry_claims.fly_metrics(d)) for d in O._docs_for(spec, law)]
    for r, c in zip(case_rows, alone, strict=True):
        assert {k: r[k] for k in O.CASE_COLUMNS[2:]} == {k: str(c[k]) for k in O.CASE_COLUMNS[2:]}
    objective, value, constraints, feasible = O.score(spec, alone)
    assert (row["objective"], row["value"], row["feasible"]) == (str(objective), str(value), str(int(feasible)))
    assert all(row[k] == str(v) for k, v in constraints.items())


def test_the_cases_are_split_into_one_chunk_per_worker():
    assert O.split_cases(list(range(5)), 2) == [[0, 1, 2], [3, 4]]
    assert O.split_cases(list(range(2)), 4) == [[0], [1]]
    assert O.split_cases([], 2) == []


@pytest.mark.parametrize("path", sorted((ROOT / "assets" / "optimize").glob("*.toml")), ids=lambda p: p.stem)
def test_every_example_spec_loads_and_validates_its_cases(path):
    spec = O.load_spec(path)
    assert spec.case_docs and spec.parameters
    assert O.design_values(spec) is not None, "the design the study starts from lies inside the bounds"
