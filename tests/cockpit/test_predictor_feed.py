"""The predictor display's feed (issue 7 item 2) on a real server: footprint messages arrive at a
live 20x session, their points are plausible, the end point of the present controls from a
fresh state is where a headless digital-only run from that state ends (alpha on the TRFCS's
program alpha_ref(V), as the feed flies an automatic session), and killing the worker process
leaves the session flying (the feed restarts it).

Correctness only: the refresh rate and the pacing with the predictor on and off are measured by
benchmarks/bench_predictor.py, not asserted here.

Tolerance of the headless comparison: 1e-9 deg in latitude and longitude (~0.1 mm) and the
same end time. Both are the same deterministic kernel (fly_digital, DLT 1 s) from the same
state and clock, so they agree exactly; the tolerance only allows for a different summation
order should the kernel change, and anything larger means the worker flew another state,
clock, table or alpha program.
"""

import asyncio
import dataclasses
import math
import os
import signal
import time

import numpy as np
import pytest

from cockpit.predictor import DEFAULT_BANKS_DEG
from cockpit.session import load_named_scenario
from sim_core import variables as C
from sim_core.dos.timing import TICKS_PER_S
from sim_core.digital import state as S
from sim_core.digital.flight import alpha_program_arrays, fly_digital
from sim_core.digital.translational import relative_speed_fps
from sim_core.dos.modes import EndReason
from sim_core.machine import load_trfcs
from sim_core.prepare import digital_setup
from tests.cockpit.helpers import TOKEN, Client, press, run, wait_mode

TOL_DEG = 1e-9


def _program():
    _, sched, _ = load_trfcs("trfcs")
    return alpha_program_arrays(sched[0], sched[1])


def _headless_end(x=None, u=None, p=None, tick=0):
    """The last row of a headless digital-only run of the nominal scenario (DLT 1 s, bank and
    beta held, alpha on the TRFCS's program alpha_ref(V), as the automatic session's feed flies
    it) from (x, u, p) at ``tick`` (default: the scenario's initial conditions)."""
    sc = dataclasses.replace(load_named_scenario("nominal"), model="3dof", dlt_s=1.0, dump_interval_s=0.0)
    st = digital_setup(sc)
    x = st.state.copy() if x is None else np.array(x, dtype=float)
    u = st.inputs.copy() if u is None else np.array(u, dtype=float)
    p = st.params.copy() if p is None else np.array(p, dtype=float)
    tables = st.flight_tables()
    rows = np.zeros((4096, C.N_CHANNELS))
    work, aux = np.zeros((6, S.N_STATE)), np.zeros(S.N_AUX)
    while True:
        n, reason, tick = fly_digital(x, u, p, tick, sc.frame_ticks, sc.end_tick, sc.stop_altitude_ft,
                                      sc.stop_velocity_fps, *tables, rows, 0, work, aux, *_program())
        last = rows[n - 1].copy()
        if int(reason) != int(EndReason.BUFFER_FULL):
            return last


def _program_alpha_deg(x, p):
    return float(np.interp(relative_speed_fps(np.asarray(x, dtype=float), np.asarray(p, dtype=float)), *_program()))


async def _footprint(c: Client, pred, timeout=20.0):
    return await c.wait_for(lambda m: m["type"] == "footprint" and pred(m), timeout=timeout)


async def _fresh_footprints(c: Client, seconds):
    """The footprints that arrive within ``seconds`` from now."""
    c.others = [m for m in c.others if m["type"] != "footprint"]
    await asyncio.sleep(seconds)
    return [m for m in c.others if m["type"] == "footprint"]


async def _settle(c: Client, srv):
    """Out of OP (a HOLD pressed in OP takes effect at the next frame boundary)."""
    if srv.status()["mode"] == "OP":
        await c.request({"type": "button", "name": "HOLD"})
    deadline = time.monotonic() + 10
    while srv.status()["mode"] == "OP":
        assert time.monotonic() < deadline
        await asyncio.sleep(0.05)


@pytest.fixture(scope="module", autouse=True)
def predictor_warm(server):
    """The first footprint of the module's server: in a fresh clone (no numba cache) the worker
    first compiles its kernels (~12 s at full priority, far longer at SCHED_IDLE beside the
    suite), which these tests' 20 s bounds are not about."""
    async def go():
        c = await Client.connect(server.url("instructor", TOKEN))
        try:
            await press(c, "IC")
            await _footprint(c, lambda m: True, timeout=300.0)
        finally:
            await c.close()

    run(go())


def _assert_end_matches(point, row):
    assert point["t_s"] == row[C.CH_T_S]
    assert abs(point["lat_deg"] - row[C.CH_LAT_DEG]) <= TOL_DEG
    assert abs(point["lon_deg"] - row[C.CH_LON_DEG]) <= TOL_DEG


def test_footprint_at_ic_matches_a_headless_3dof_run(server):
    async def go():
        c = await Client.connect(server.url("instructor", TOKEN))
        try:
            if c.hello["status"]["mode"] != "IC":
                await press(c, "IC")
            f = await _footprint(c, lambda m: m["tick"] == 0 and m["mode"] == "IC")
            return f
        finally:
            await c.close()

    f = run(go())
    end = _headless_end()
    _assert_end_matches(f["current"], end)
    st = digital_setup(load_named_scenario("nominal"))
    assert f["alpha"] == "program" and f["current"]["bank_deg"] == 0.0
    assert f["current"]["alpha_deg"] == pytest.approx(_program_alpha_deg(st.state, st.params), abs=1e-9)
    # the fan's bank-0 member is the same flight as the present controls (bank 0 at IC)
    zero = next(q for q in f["points"] if q["bank_deg"] == 0.0)
    _assert_end_matches(zero, end)


def test_footprints_arrive_at_20x_and_are_plausible(server):
    async def go():
        c = await Client.connect(server.url("instructor", TOKEN))
        try:
            if c.hello["status"]["mode"] != "IC":
                await press(c, "IC")
            r = await c.request({"type": "time_scale", "value": 20})
            assert r["type"] == "ack", r
            await press(c, "OP")
            await wait_mode(c, "OP")
            got = await _fresh_footprints(c, 4.0)
            t_now = (await c.latest())["t_s"]
            await press(c, "HOLD")
            return got, t_now
        finally:
            await c.close()

    got, t_now = run(go())
    assert len(got) >= 3, f"only {len(got)} footprints in 4 s at 20x"
    ticks = [f["tick"] for f in got]
    assert ticks == sorted(ticks) and len(set(ticks)) == len(ticks)  # each from a newer state
    for f in got:
        assert f["source"] == "live" and f["mode"] == "OP" and f["alpha"] == "program"  # auto: the TRFCS's
        assert f["t_s"] == f["tick"] / TICKS_PER_S
        assert 0.0 <= f["t_s"] <= t_now + 1.0  # a state of this flight (a frame ahead at most; OP at IC: 0)
        assert math.isfinite(f["compute_ms"]) and f["compute_ms"] > 0.0
        pts = f["points"]
        assert [q["bank_deg"] for q in pts] == list(DEFAULT_BANKS_DEG)
        for q in pts + [f["current"]]:
            for k in ("lat_deg", "lon_deg", "t_s", "h_ft", "v_fps", "miss_nm"):
                assert isinstance(q[k], float) and math.isfinite(q[k]), (k, q)
            assert q["t_s"] > f["t_s"]  # flown ahead of the state
            assert q["end_reason"] in ("end_of_entry_velocity", "stop_altitude", "tf")
        by_bank = {q["bank_deg"]: q for q in pts}
        # the eastward entry: left bank (negative) turns north, right bank south, symmetric
        assert by_bank[-45.0]["lat_deg"] > by_bank[0.0]["lat_deg"] > by_bank[45.0]["lat_deg"]
        assert by_bank[-45.0]["lat_deg"] == pytest.approx(-by_bank[45.0]["lat_deg"], abs=1e-6)
        # wings level flies farthest down range: the steep banks land short, far from the target
        assert by_bank[0.0]["lon_deg"] > by_bank[75.0]["lon_deg"]
        assert by_bank[0.0]["miss_nm"] < by_bank[75.0]["miss_nm"]
        assert by_bank[0.0]["miss_nm"] < by_bank[-75.0]["miss_nm"]
        # the present controls' end point lies within the fan's latitudes
        lats = [q["lat_deg"] for q in pts]
        assert min(lats) - 1e-9 <= f["current"]["lat_deg"] <= max(lats) + 1e-9


def test_current_end_point_of_a_held_state_matches_a_headless_3dof_run(server):
    async def go():
        c = await Client.connect(server.url("instructor", TOKEN))
        try:
            await _settle(c, server)
            await press(c, "OP")  # fly on a little: a mid-flight state with the TRFCS's own alpha and bank
            await wait_mode(c, "OP")
            await asyncio.sleep(1.5)
            await press(c, "HOLD")
            await wait_mode(c, "HOLD")
            r = await c.request({"type": "debug", "action": "predictor_state"})
            assert r["type"] == "ack", r
            state = r["result"]["state"]
            f = await _footprint(c, lambda m: m["tick"] == state["tick"] and m["mode"] == "HOLD")
            return state, f
        finally:
            await c.close()

    state, f = run(go())
    assert state["t_s"] > 10.0
    end = _headless_end(np.array(state["x"]), np.array(state["u"]), np.array(state["p"]), state["tick"])
    _assert_end_matches(f["current"], end)
    assert f["current"]["bank_deg"] == pytest.approx(math.degrees(state["u"][2]))
    assert f["current"]["alpha_deg"] == pytest.approx(_program_alpha_deg(state["x"], state["p"]), abs=1e-9)


def test_killing_the_worker_leaves_the_session_flying(server):
    async def go():
        c = await Client.connect(server.url("instructor", TOKEN))
        try:
            st = server.status()["predictor"]
            assert st["state"] == "running" and st["pid"], st
            pid, starts = st["pid"], st["starts"]
            await _settle(c, server)
            await press(c, "OP")
            await wait_mode(c, "OP")
            os.kill(pid, signal.SIGKILL)
            t0 = (await c.latest())["t_s"]
            await asyncio.sleep(2.0)
            m = await c.latest()
            assert m["mode"] == "OP" and m["t_s"] > t0 + 20.0, (t0, m["t_s"])  # 2 s of wall at 20x: ~40 s flown
            # the feed noticed, restarted the worker, and footprints come again
            deadline = time.monotonic() + 30
            while True:
                st = server.status()
                p = st["predictor"]
                if p["starts"] > starts and p["state"] == "running" and p["pid"] != pid:
                    break
                assert time.monotonic() < deadline, p
                await asyncio.sleep(0.2)
            assert p["deaths"] >= 1 and st["fault"] is None and st["mode"] == "OP"
            f = await _footprint(c, lambda m: m["mode"] == "OP" and m["t_s"] > t0 + 20.0, timeout=20)
            await press(c, "HOLD")
            return f
        finally:
            await c.close()

    f = run(go())
    assert all(math.isfinite(q["lat_deg"]) for q in f["points"])


def test_predictor_off_and_on(server):
    async def go():
        c = await Client.connect(server.url("instructor", TOKEN))
        try:
            r = await c.request({"type": "debug", "action": "predictor_off"})
            assert r["type"] == "ack" and r["result"]["enabled"] is False, r
            await _settle(c, server)
            await press(c, "OP")
            await asyncio.sleep(1.0)
            quiet = await _fresh_footprints(c, 1.5)
            assert server.status()["predictor"]["pid"] is None
            r = await c.request({"type": "debug", "action": "predictor_on"})
            assert r["type"] == "ack" and r["result"]["enabled"] is True, r
            f = await _footprint(c, lambda m: m["mode"] == "OP", timeout=20)
            await press(c, "HOLD")
            return quiet, f
        finally:
            await c.close()

    quiet, f = run(go())
    assert quiet == []
    assert f["points"]
