"""The one reader of the project's tables: CSV (pyarrow's parser: exact to the bit for the
shortest-repr numbers the project writes) and Parquet, into named numpy columns. A malformed row
is an error naming the file, the line and the reason, never dropped; only a torn last line (no
newline: a kill mid-write) may be set aside, and only when the caller allows it (the sweep's
resumable results.csv), which the result says."""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np


class TableError(ValueError):
    """A table that cannot be read; the message names the file and the line."""


@dataclass
class Table:
    header: tuple
    columns: dict  # name -> numpy array (float64, int64, or object array of str)
    torn_last_line: bool = False  # a partial last line was set aside

    def __len__(self):
        return len(next(iter(self.columns.values()))) if self.columns else 0

    def rows(self) -> list[dict]:
        """One dict a row, Python values (int, float, str) in header order."""
        lists = [self.columns[name].tolist() for name in self.header]
        return [dict(zip(self.header, values)) for values in zip(*lists)]


def _lines(data: bytes, comment: str | None):
    """(line number, text) of the data lines: blank lines and, with ``comment``, comment lines
    left out, numbers kept for the messages."""
    out = []
    for number, line in enumerate(data.decode("utf-8").splitlines(), start=1):
        if not line.strip() or (comment and line.lstrip().startswith(comment)):
            continue
        out.append((number, line))
    return out


def _diagnose(path, lines, header, kinds):
    """The first malformed line, as pyarrow does not say which line it is."""
    for number, cells in ((n, next(csv.reader([text]))) for n, text in lines[1:]):
        if len(cells) != len(header):
            return f"{path}: line {number}: {len(cells)} cells, expected {len(header)} ({','.join(header)})"
        for name, cell in zip(header, cells):
            kind = kinds[name]
            try:
                if kind is int:
                    int(cell)
                elif kind is float:
                    float(cell)
            except ValueError:
                what = "a whole number" if kind is int else "a number"
                return f"{path}: line {number}: {name} = {cell!r} is not {what}"
    return None


def read_csv(path, *, text_columns=(), int_columns=(), comment: str | None = None, allow_torn_last_line=False,
             required=(), as_text=False) -> Table:
    """A CSV table with a header line; every column float64 but ``text_columns`` (str) and
    ``int_columns`` (int64). ``required``: column names that must be in the header.
    ``as_text``: every column str, each cell as written (for a caller that writes the rows back
    unchanged: the optimization study's resumable CSV files)."""
    import pyarrow as pa
    import pyarrow.csv as pc

    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise TableError(f"{path}: cannot read ({exc.strerror or exc})") from None
    torn = False
    if allow_torn_last_line and data and not data.endswith(b"\n"):
        data, torn = data[: data.rfind(b"\n") + 1], True
    lines = _lines(data, comment)
    if not lines:
        raise TableError(f"{path}: no header line")
    header = tuple(next(csv.reader([lines[0][1]])))
    missing = [name for name in required if name not in header]
    if missing or len(set(header)) != len(header):
        raise TableError(f"{path}: line {lines[0][0]}: header {','.join(header)!r} "
                         + (f"lacks {', '.join(missing)}" if missing else "repeats a column"))
    kinds = {name: str if as_text or name in text_columns else int if name in int_columns else float
             for name in header}
    types = {str: pa.string(), int: pa.int64(), float: pa.float64()}
    body = "\n".join(text for _, text in lines).encode() + b"\n"
    try:
        table = pc.read_csv(io.BytesIO(body), read_options=pc.ReadOptions(use_threads=False), convert_options=pc.ConvertOptions(
            column_types={name: types[kinds[name]] for name in header}, null_values=[],
            strings_can_be_null=False, quoted_strings_can_be_null=False))
    except pa.ArrowInvalid as exc:
        raise TableError(_diagnose(path, lines, header, kinds) or f"{path}: {exc}") from None
    columns = {}
    for name in header:
        column = table.column(name)
        columns[name] = (np.array(column.to_pylist(), dtype=object) if kinds[name] is str
                         else column.to_numpy())
    return Table(header, columns, torn)


def read_parquet(path, text_columns=("mode",)) -> Table:
    import pyarrow.parquet as pq

    path = Path(path)
    try:
        table = pq.read_table(path)
    except (OSError, ValueError) as exc:
        raise TableError(f"{path}: not a readable Parquet file ({exc})") from None
    header = tuple(table.column_names)
    columns = {name: (np.array(table.column(name).to_pylist(), dtype=object) if name in text_columns
                      else table.column(name).to_numpy()) for name in header}
    return Table(header, columns)


def read_table(path, **options) -> Table:
    """CSV or Parquet (by the file's suffix) through the same columns."""
    if Path(path).suffix == ".parquet":
        return read_parquet(path, options.get("text_columns", ("mode",)))
    return read_csv(path, **options)
