"""cockpit.client against a real server (python run_sim.py serve on a loopback port): a scripted
instructor session to the end of the entry, a 3-channel 10 Hz subscription, the live history
against the run's telemetry.parquet, refused commands raising with the server's reason."""

import math
import re
import time

import httpx
import numpy as np
import pyarrow.parquet as pq
import pytest

from cockpit.client import AsyncClient, Client, CommandRefused, ConnectionFailed
from sim_core import variables as C
from tests.cockpit.helpers import TOKEN, run

BAD_TIC = {"altitude_ft": -5.0, "latitude_deg": 95.0, "longitude_deg": 0.0, "velocity_fps": 24000.0,
           "flight_path_deg": -1.0, "heading_deg": 0.0, "bogus": 1.0}


def instructor(server) -> Client:
    return Client(f"{server.base}/instructor?token={TOKEN}")  # the URL serve prints: role and token from it


def printed_tolerance(name: str, value: float) -> float:
    """Half a unit of the last place the teletype prints (Fw.d: 0.5e-d; Ew.d: relative)."""
    kind, digits = re.match(r"([FEI])\d+(?:\.(\d+))?", C.BY_NAME[name].print_format).groups()
    d = int(digits or 0)
    if kind == "F":
        return 0.5 * 10.0 ** -d * 1.0001
    if kind == "I":
        return 0.5
    return 0.5 * 10.0 ** -d * 10.0 ** math.floor(math.log10(abs(value)) + 1) * 1.0001 if value else 1e-300


def test_scripted_instructor_session_to_the_end_of_the_entry(server):
    with instructor(server) as c:
        assert c.role == "instructor"
        c.press("IC")
        assert c.wait_until(mode="IC", timeout_s=10)["t_s"] == 0.0
        # a TIC with bad values: refused with one message per bad field, nothing changed
        with pytest.raises(CommandRefused) as refused:
            c.tic(**BAD_TIC)
        assert {"altitude_ft", "latitude_deg", "bogus"} <= set(refused.value.fields), refused.value.fields
        assert "altitude_ft" in refused.value.reason
        initial = dict(c.hello["session"]["initial"])
        # a late-entry state, so that the flight to END takes ~20 s of wall time at 20x, not a
        # whole entry's ~110 s (the session's path to END is the same from any state)
        good = {**initial, "altitude_ft": 150000.0, "velocity_fps": 5000.0, "flight_path_deg": -2.0}
        assert c.tic(**good)["mode"] == "IC"
        at_ic = c.wait_until(mode="IC", timeout_s=10)
        assert abs(at_ic["h_ft"] - good["altitude_ft"]) < 1.0, at_ic["h_ft"]
        c.time_scale(20)
        c.press("OP")
        c.wait_until(t_s=100.0, timeout_s=60)
        c.press("HOLD")
        held = c.wait_until(mode="HOLD", timeout_s=10)
        time.sleep(0.3)
        assert c.wait_until(mode="HOLD", timeout_s=5)["t_s"] == held["t_s"]  # time stands still
        c.press("DUMP")
        dump = c.wait_dump(timeout_s=10)
        assert dump["kind"] == "dump" and dump["mode"] == "HOLD"
        assert set(dump["values"]) == set(C.PRINTOUT)
        for name, printed in dump["values"].items():  # the DUMP is the frozen frame, as printed
            assert abs(printed - held[name]) <= printed_tolerance(name, held[name]), (name, printed, held[name])
        c.press("OP")
        end = c.wait_until(mode="END", timeout_s=400)  # the rest of the entry at 20x (generous: a loaded CI box)
        final = c.wait_dump(kind="final", timeout_s=30)
        # /api/status and status() answer the last status published (at most ~1 s old, issue 14):
        # the END frame can reach the client before the status that reports it
        deadline = time.monotonic() + 5.0
        st = c.status()
        while st["mode"] != "END" and time.monotonic() < deadline:
            time.sleep(0.2)
            st = c.status()
    assert st["mode"] == "END" and st["end_reason"] in ("stop_altitude", "end_of_entry_velocity"), st["end_reason"]
    assert end["t_s"] > 100.0 and end["h_ft"] < good["altitude_ft"], end
    assert final["values"]["t_s"] == pytest.approx(end["t_s"], abs=1.0)


def test_subscription_three_channels_at_10_hz_from_one_frame(server):
    with instructor(server) as inst, Client(server.base, role="observer") as obs:
        assert obs.role == "observer"
        inst.press("IC")
        inst.time_scale(20)
        inst.press("OP")
        inst.wait_until(t_s=5.0, timeout_s=30)
        sub = obs.subscribe(["h_ft", "v_fps", "h_ft"], 10)
        assert sub.channels == ["h_ft", "v_fps"] and sub.rate_hz == 10.0
        got = []
        t0 = time.perf_counter()
        for frame in sub:
            got.append((time.perf_counter(), frame))
            if got[-1][0] - t0 > 6.0:
                break
        more = sub.add(["q_dps"])  # var_add
        assert more["channels"] == ["h_ft", "v_fps", "q_dps"]
        sub.pending()  # the frames received before the ack are the old list's
        added = sub.next(timeout_s=5)
        slower = sub.set_rate(2.0)  # var_cycle
        assert slower["rate_hz"] == 2.0
        inst.press("HOLD")
        inst.wait_until(mode="HOLD", timeout_s=10)
        history = obs.history(["h_ft", "v_fps"])
        sub.close()
        full = obs.wait_until(mode="HOLD", timeout_s=5)
        leftover = list(sub)  # closed: what was received before the close, then the iterator ends
    assert all("q_dps" in f and len(f) == 5 for f in leftover), leftover[:2]
    assert all(set(f) == {"t_s", "mode", "h_ft", "v_fps"} for _, f in got), got[0]
    assert set(added) == {"t_s", "mode", "h_ft", "v_fps", "q_dps"}
    assert set(C.CHANNEL_NAMES) <= set(full)  # closed: the default stream again
    span = got[-1][0] - got[0][0]
    rate = (len(got) - 1) / span
    assert 9.0 <= rate <= 11.0, f"{rate:.2f} frames a second over {span:.1f} s"
    # every value from one published frame: the digital channels are those of the last digital
    # frame flown (held between frames, as the D-A channels held them), so each (h, v) pair is
    # exactly a recorded row's, of the frame at or within one DLT before the message's t_s
    t_rows = history["t_s"]
    for _, f in got:
        assert f["mode"] == "OP"
        k = np.flatnonzero((history["h_ft"] == f["h_ft"]) & (history["v_fps"] == f["v_fps"]))
        assert len(k) == 1, f
        assert t_rows[k[0]] <= f["t_s"] + 1e-9 and f["t_s"] - t_rows[k[0]] <= 1.0 + 1e-9, (f, t_rows[k[0]])
    t = [f["t_s"] for _, f in got]
    assert all(b > a for a, b in zip(t, t[1:]))


def test_history_equals_the_runs_telemetry_parquet(server):
    with instructor(server) as c:
        c.press("IC")
        c.time_scale(20)
        c.press("OP")
        c.wait_until(t_s=40.0, timeout_s=60)
        c.press("TS")  # to real time: the DLT changes within the flight (1 s, then 0.1 s)
        time.sleep(1.5)
        c.press("HOLD")
        c.wait_until(mode="HOLD", timeout_s=10)
        span = c.history(None, 10.0, 40.5)
        every = c.history(None)
        df = c.history(["h_ft", "mode"], 10.0, 40.5, as_pandas=True)
        with pytest.raises(CommandRefused) as backwards:
            c.history(["h_ft"], 50.0, 10.0)
        with pytest.raises(CommandRefused) as unknown:
            c.history(["h_ft", "nope"])
        with pytest.raises(CommandRefused) as no_flight:
            c.history(["h_ft"], flight=999)
        run_id = c.status()["recording"]["run"]
        c.scenario("nominal")  # ends the session: its run folder's files are written
    assert backwards.value.status == 400 and "before start_s" in backwards.value.reason
    assert unknown.value.status == 400 and list(unknown.value.fields) == ["channels.1"]
    assert "nope" in unknown.value.fields["channels.1"]
    assert no_flight.value.status == 404
    assert span.dtype.names == C.CHANNEL_NAMES and span["t_s"][0] == 10.0 and span["t_s"][-1] <= 40.5
    assert np.all(np.diff(every["t_s"]) > 0) and np.any(np.diff(every["t_s"]) < 0.5)  # the 0.1 s frames
    table = pq.read_table(server.runs_dir / run_id / "telemetry.parquet")
    t = table.column("t_s").to_numpy()
    start = int(np.flatnonzero(np.diff(t) <= 0)[-1]) + 1 if np.any(np.diff(t) <= 0) else 0  # the last flight
    t = t[start:]
    assert np.array_equal(t, every["t_s"])  # the whole flight, row for row
    rows = (t >= 10.0) & (t <= 40.5)
    for name in C.CHANNEL_NAMES:
        col = table.column(name).to_numpy(zero_copy_only=False)[start:][rows]
        if name == "mode":
            assert list(col) == list(span["mode"])
        else:
            assert np.array_equal(col, span[name], equal_nan=True), name
    assert list(df.columns) == ["t_s", "h_ft", "mode"] and np.array_equal(df["h_ft"].to_numpy(), span["h_ft"])


def test_refused_commands_raise_with_the_servers_reason(server):
    with Client(server.base) as obs:  # observer by default
        with pytest.raises(CommandRefused, match="observers watch"):
            obs.press("OP")
        with pytest.raises(CommandRefused) as bad_channel:
            obs.subscribe(["h_ft", "h_fps"], 10)
        assert list(bad_channel.value.fields) == ["channels.1"] and "h_fps" in bad_channel.value.reason
        with pytest.raises(CommandRefused, match="rate_hz"):
            obs.subscribe(["h_ft"], 0)
    with Client(server.base, role="pilot") as pilot:
        with pytest.raises(CommandRefused, match="outside its travel"):
            pilot.slider("tdot_cmd", 99.0)
        with pytest.raises(CommandRefused, match="the instructor's"):
            pilot.press("OP")
    with pytest.raises(ConnectionFailed, match="valid token") as wrong:
        Client(server.base, role="instructor", token="wrong").connect()
    assert wrong.value.code == 4401
    # the history endpoint, over plain HTTP: each bad parameter a 400 naming it, as JSON
    for query, field in (("channels=h_ft&channels=v_fps", "channels"), ("channel=h_ft", "channel"),
                         ("start_s=nan", "start_s"), ("start_s=-1", "start_s"), ("end_s=1e400", "end_s"),
                         ("flight=1.5", "flight"), ("channels=", "channels"), ("channels=h_ft,,T", "channels.1")):
        r = httpx.get(f"{server.base}/api/history?{query}", timeout=10)
        assert r.status_code == 400 and r.json()["type"] == "error" and field in r.json()["fields"], (query, r.text)
    ok = httpx.get(f"{server.base}/api/history?channels=h_ft&start_s=0", timeout=10).json()
    assert ok["type"] == "history" and ok["channels"] == ["t_s", "h_ft"] and ok["rows"] == len(ok["columns"]["h_ft"])


def test_async_client_is_the_same_client(server):
    async def go():
        async with AsyncClient(server.base, role="instructor", token=TOKEN) as c:
            await c.press("IC")
            sub = await c.subscribe(["t_s", "alpha_deg"], 20)
            frames = [await sub.__anext__() for _ in range(3)]
            refused = None
            try:
                await c.tic(altitude_ft=1.0)
            except CommandRefused as exc:
                refused = exc
            return frames, refused, await c.ping()

    frames, refused, rtt = run(go())
    assert all(set(f) == {"t_s", "mode", "alpha_deg"} and f["mode"] == "IC" for f in frames)
    assert refused is not None and "latitude_deg" in refused.fields and rtt > 0
