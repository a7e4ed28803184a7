"""GET /api/history: the live session's recording so far, by channel and simulated-time span.

The rows are the executive's own (one per digital frame flown in OP), the very rows the run's
telemetry.parquet / .csv are written from when the session ends, so a span read live equals the
same span of the file. A session's recording holds every flight since it started: IC and TIC
rebuild the machine and time starts again at 0, so the rows are split into **flights** where
each began (``Executive.flight_starts``: the row count at each rebuild, the frame the journal's
IC / TIC entry names);
``flight`` picks one (default -1: the latest, the one flying now, possibly still empty).

``select`` runs in the core thread (it reads the executive) and copies only the rows and
columns asked for; ``body`` turns them into the JSON answer outside it.
"""

from __future__ import annotations

import json

import numpy as np

from cockpit import protocol as P
from sim_core import variables as C

MAX_VALUES = 2_000_000  # rows x columns in one answer (about 40 MB of JSON); beyond it: 413


class HistoryError(Exception):
    def __init__(self, status: int, reason: str, fields: dict | None = None):
        super().__init__(reason)
        self.status, self.reason, self.fields = status, reason, fields or {}


def flight_bounds(ex) -> list[tuple[int, int]]:
    """[(first row, end row)] of each flight of the executive's recording, in order."""
    edges = list(ex.flight_starts)
    return [(a, b) for a, b in zip(edges, edges[1:] + [ex.frame])]


def select(ex, q: P.HistoryQuery) -> dict:
    """Core thread: the rows of flight ``q.flight`` with start_s <= t_s <= end_s, the asked
    channels (t_s first, always), copied out of the executive."""
    names = ["t_s"] + [n for n in dict.fromkeys(q.channels or C.CHANNEL_NAMES) if n != "t_s"]
    flights = flight_bounds(ex)
    try:
        a, b = flights[q.flight]
    except IndexError:
        raise HistoryError(404, f"history: flight {q.flight}: this session has {len(flights)} "
                                f"(0..{len(flights) - 1}, or -1 for the latest)", {"flight": "no such flight"}) from None
    index = q.flight % len(flights)
    every = ex.telemetry()
    rows = every[a:b]
    t = rows[:, C.CH_T_S]
    end = np.inf if q.end_s is None else q.end_s
    lo, hi = int(np.searchsorted(t, q.start_s, "left")), int(np.searchsorted(t, end, "right"))
    if (hi - lo) * len(names) > MAX_VALUES:
        raise HistoryError(413, f"history: {hi - lo} rows x {len(names)} channels is over {MAX_VALUES:,} values: "
                                f"ask for fewer channels or a shorter span")
    cols = [P.CHANNEL_INDEX[n] for n in names]
    return {"names": names, "values": rows[lo:hi][:, cols].copy(), "flight": index,
            "flights": [{"flight": k, "rows": e - s, "start_s": float(every[s, C.CH_T_S]) if e > s else None,
                         "end_s": float(every[e - 1, C.CH_T_S]) if e > s else None}
                        for k, (s, e) in enumerate(flights)]}


def body(sel: dict, q: P.HistoryQuery, extra: dict) -> str:
    """The JSON answer: columns by name (``mode`` as names, non-finite values as null)."""
    from sim_core.batch import mode_name

    values = sel["values"]
    columns = {}
    for k, name in enumerate(sel["names"]):
        col = values[:, k]
        if name == "mode":
            columns[name] = [mode_name(m) for m in col]
        elif np.isfinite(col).all():
            columns[name] = col.tolist()
        else:
            columns[name] = [v if np.isfinite(v) else None for v in col.tolist()]
    msg = {"type": "history", **extra, "flight": sel["flight"], "flights": sel["flights"],
           "start_s": q.start_s, "end_s": q.end_s, "rows": int(values.shape[0]), "channels": sel["names"],
           "columns": columns}
    return json.dumps(msg, separators=(",", ":"), allow_nan=False)


__all__ = ["HistoryError", "MAX_VALUES", "body", "flight_bounds", "select"]
