"""sim_core.tables: one reader for CSV and Parquet. A malformed row is an error naming the file
and its line (the sweep's results reader used to drop it, shrinking a Monte Carlo unseen); only
a torn last line is set aside, and only where asked; CSV and Parquet of one run read the same."""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest

from sim_core.batch import record_batch
from sim_core.scenario import scenario_from_dict
from sim_core.studies.sweep import read_results
from sim_core.tables import TableError, read_csv, read_table
from tests.test_scenario_validation import base_doc

RESULTS = "run_id,x,end_reason\n0,1.5,tf\n1,-2.25,stop_altitude\n2,nan,tf\n"


@pytest.mark.parametrize("bad_line, reason", [
    ("7,1.0", "2 cells, expected 3"),
    ("7,1.0,tf,9", "4 cells, expected 3"),
    ("7,abc,tf", "x = 'abc' is not a number"),
    ("7,,tf", "x = '' is not a number"),
    ("7.5,1.0,tf", "run_id = '7.5' is not a whole number"),
])
def test_malformed_row_names_file_and_line(tmp_path, bad_line, reason):
    path = tmp_path / "results.csv"
    lines = RESULTS.splitlines()
    path.write_text("\n".join(lines[:2] + [bad_line] + lines[2:]) + "\n")
    with pytest.raises(TableError) as info:
        read_results(path)
    assert str(info.value) == f"{path}: line 3: {reason}" + (" (run_id,x,end_reason)" if "cells" in reason else "")


def test_rows_are_exact_and_typed(tmp_path):
    values = [0.1, 1.0 / 3.0, 5e-324, 1.7976931348623157e308, -0.0, 2.2250738585072014e-308, math.inf]
    path = tmp_path / "t.csv"
    path.write_text("run_id,x,end_reason\n" + "".join(f"{i},{v!r},tf\n" for i, v in enumerate(values)))
    rows = read_results(path)
    assert [type(r["run_id"]) for r in rows] == [int] * len(values)
    assert all(struct.pack("d", r["x"]) == struct.pack("d", v) for r, v in zip(rows, values))
    assert {r["end_reason"] for r in rows} == {"tf"}
    path.write_text(RESULTS)
    assert math.isnan(read_results(path)[2]["x"])


def test_torn_last_line_only_where_asked(tmp_path):
    path = tmp_path / "results.csv"
    path.write_text(RESULTS + "3,4.")  # killed mid-write
    assert [r["run_id"] for r in read_results(path)] == [0, 1, 2]
    table = read_csv(path, text_columns=("end_reason",), int_columns=("run_id",), allow_torn_last_line=True)
    assert table.torn_last_line and len(table) == 3
    with pytest.raises(TableError, match="line 5: 2 cells"):
        read_csv(path, text_columns=("end_reason",), int_columns=("run_id",))


def test_comments_blank_lines_and_required_columns(tmp_path):
    path = tmp_path / "p.csv"
    path.write_text("# made by hand\n\nv_fps,rtg_nm\n# a note\n1.0,2.0\n\n3.0,4.0\n")
    table = read_csv(path, comment="#", required=("v_fps",))
    assert table.header == ("v_fps", "rtg_nm") and table.columns["rtg_nm"].tolist() == [2.0, 4.0]
    with pytest.raises(TableError, match=r"line 3: header 'v_fps,rtg_nm' lacks crtg_nm"):
        read_csv(path, comment="#", required=("crtg_nm",))
    path.write_text("# made by hand\nv_fps,rtg_nm\n1.0,2.0\n# a note\n3.0\n")
    with pytest.raises(TableError, match=r"p.csv: line 5: 1 cells, expected 2"):
        read_csv(path, comment="#")


def test_csv_and_parquet_of_a_run_read_the_same(tmp_path):
    doc = base_doc()
    doc["run"]["tf_s"] = 30.0
    record_batch(scenario_from_dict(doc), tmp_path)
    csv_table = read_table(tmp_path / "telemetry.csv", text_columns=("mode",))
    pq_table = read_table(tmp_path / "telemetry.parquet")
    assert csv_table.header == pq_table.header and len(csv_table) == len(pq_table) > 10
    for name in csv_table.header:
        a, b = csv_table.columns[name], pq_table.columns[name]
        if name == "mode":
            assert a.tolist() == b.tolist() and "OP" in a.tolist()
        else:
            assert a.dtype == np.float64 and a.tobytes() == b.tobytes(), name


def test_study_rows_keep_their_cells_as_written_and_refuse_a_malformed_row(tmp_path):
    """The optimization study reads trials.csv / cases.csv through the same reader, as text (a
    resumed study writes the rows back unchanged: "" stays "", 3 stays 3, not 3.0)."""
    from sim_core.studies.optimize import read_rows

    path = tmp_path / "cases.csv"
    path.write_text('trial,case,end_reason,pitch_swings,ts_ratio_fixed\nfixed35,0,tf,3,\n'
                    'baseline,1,"a, b",0,nan\n')
    assert read_rows(path) == [
        {"trial": "fixed35", "case": "0", "end_reason": "tf", "pitch_swings": "3", "ts_ratio_fixed": ""},
        {"trial": "baseline", "case": "1", "end_reason": "a, b", "pitch_swings": "0", "ts_ratio_fixed": "nan"}]
    assert read_rows(tmp_path / "not_there.csv") == []
    path.write_text("trial,case\n0,1\n1\n")
    with pytest.raises(TableError, match=r"cases\.csv: line 3: 1 cells, expected 2"):
        read_rows(path)
