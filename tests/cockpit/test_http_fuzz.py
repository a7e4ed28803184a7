"""The HTTP API fuzzed from its own OpenAPI description: schemathesis generates requests for
every operation FastAPI declares (valid and invalid parameters: path, query, the token), each
sent to a live server twice, as generated and with the real instructor token in place of the
generated one (so the run-file paths are explored past the token check). No answer may be a
5xx, and nothing may change: the machine's state hash, its mode and time, and the run folders
(names, sizes, modification times) are the same after the fuzz as before."""

from __future__ import annotations

import asyncio

import httpx
import pytest
import schemathesis
from hypothesis import HealthCheck, given, settings

from cockpit.server import ServerConfig, create_app
from tests.cockpit.helpers import TOKEN, Client, press, run, state_hash, wait_mode

EXAMPLES = 150  # per operation and generation mode (fewer when the operation has fewer cases)


def api_schema():
    """The OpenAPI of the app the server runs (built, not started: no core, no lifespan)."""
    app = create_app(ServerConfig(viser_port=None, runs_dir=None, predictor=False))
    return schemathesis.openapi.from_dict(app.app.openapi())


def snapshot_runs(runs_dir) -> dict:
    return {str(p.relative_to(runs_dir)): (p.stat().st_size, p.stat().st_mtime_ns)
            for p in sorted(runs_dir.rglob("*")) if p.is_file()}


async def _held_state(server):
    c = await Client.connect(server.url("instructor", TOKEN))
    await press(c, "IC")
    await press(c, "OP")
    await asyncio.sleep(0.5)
    await press(c, "HOLD")
    await wait_mode(c, "HOLD")
    await asyncio.sleep(0.3)
    h = await state_hash(c)
    t = (await c.latest())["t_s"]
    await c.close()
    return h, t


def test_http_api_fuzz_no_5xx_no_state_change(server):
    before_hash, before_t = run(_held_state(server))
    runs_before = snapshot_runs(server.runs_dir)
    schema = api_schema()
    ops = [r.ok() for r in schema.get_all_operations()]
    assert {op.path for op in ops} >= {"/", "/instructor", "/api/status", "/api/runs", "/api/runs/{run}/{name}"}
    seen = {"calls": 0, "codes": {}}
    http = httpx.Client(base_url=server.base, timeout=10)

    def send(case, token=None):
        query = dict(case.query or {})
        if token is not None:
            query["token"] = token
        r = http.request(case.method, case.formatted_path, params=query, headers=case.headers or None)
        seen["calls"] += 1
        seen["codes"][r.status_code] = seen["codes"].get(r.status_code, 0) + 1
        assert r.status_code < 500, (case.method, case.formatted_path, query, r.status_code, r.text[:300])

    modes = [schemathesis.GenerationMode.POSITIVE, schemathesis.GenerationMode.NEGATIVE]
    for op in ops:
        takes_token = any(p.name == "token" for p in op.query)
        has_parameters = bool(list(op.query) or list(op.path_parameters))
        for mode in modes if has_parameters else modes[:1]:  # nothing to make invalid: one case
            @given(case=op.as_strategy(generation_mode=mode))
            @settings(max_examples=EXAMPLES, deadline=None, database=None,
                      suppress_health_check=list(HealthCheck))
            def fuzz(case):
                send(case)
                if takes_token:
                    send(case, TOKEN)

            fuzz()
    # the real recordings and files, and names beside them, with and without the token
    listing = http.get("/api/runs", params={"token": TOKEN}).json()
    assert listing, "the live session's recording is listed"
    for entry in listing:
        for name in ("journal.jsonl", "summary.json", "telemetry.csv", "../journal.jsonl", "dump.txt%00", "x"):
            for token in (TOKEN, None, TOKEN + "x"):
                r = http.get(f"/api/runs/{entry['run']}/{name}", params={"token": token} if token else {})
                assert r.status_code in (200, 403, 404), (entry["run"], name, r.status_code)
    http.close()
    after_hash, after_t = run(_held_state_unchanged(server))
    print(f"\n{seen['calls']} requests over {len(ops)} operations: {seen['codes']}")
    assert seen["calls"] > 300
    assert after_hash == before_hash and after_t == before_t
    assert snapshot_runs(server.runs_dir) == runs_before


async def _held_state_unchanged(server):
    c = await Client.connect(server.url("instructor", TOKEN))
    m = await c.latest()
    h = await state_hash(c)
    await c.close()
    assert m["mode"] == "HOLD"
    return h, m["t_s"]


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    from tests.cockpit.helpers import ServerProcess

    srv = ServerProcess(tmp_path_factory.mktemp("fuzz") / "runs")
    yield srv
    srv.stop()
