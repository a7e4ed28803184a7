"""Rewind, fly out and take control on a live server (real uvicorn, real websocket): a flight
flown with the pilot's inputs, rewound to a DUMP instant and to an instant the instructor held
at, stands in HOLD with the original flight's state hash there; flown out with other inputs it is
a branch whose journal names its parent; both journals replay headless with every hash verified,
and the parent's recording is unchanged byte for byte. Bad rewinds are refused and change nothing."""

import asyncio
import json

from sim_core.replay import replay
from tests.cockpit.helpers import TOKEN, Client, ServerProcess, press, run, state_hash, wait_mode


async def _status(c: Client, pred, timeout=10.0):
    t0 = asyncio.get_running_loop().time()
    while True:
        st = (await c.request({"type": "debug", "action": "stats"})) and c.status
        if st is not None and pred(st):
            return st
        if asyncio.get_running_loop().time() - t0 > timeout:
            raise TimeoutError(f"status never matched: {st}")
        await asyncio.sleep(0.1)


class _Watcher(Client):
    """The instructor, keeping every pushed status that shows a rewind in progress."""

    def _dispatch(self, m):
        if m.get("type") == "status" and m.get("rewinding"):
            self.rewinding_seen = getattr(self, "rewinding_seen", []) + [m["rewinding"]]
        return super()._dispatch(m)


def _journal(path):
    return [json.loads(line) for line in path.read_text().splitlines()]


def test_rewind_fly_out_and_take_control(tmp_path):
    srv = ServerProcess(tmp_path / "runs")
    try:
        async def go():
            inst = await _Watcher.connect(srv.url("instructor", TOKEN))
            pilot = await Client.connect(srv.url("pilot"))
            assert (await inst.request({"type": "time_scale", "value": 20}))["type"] == "ack"
            await press(inst, "OP")
            await wait_mode(inst, "OP")
            assert (await pilot.request({"type": "control", "mode": "manual"}))["type"] == "ack"
            for k, v in enumerate((2.0, -1.5, 3.0)):
                assert (await pilot.request({"type": "slider", "name": "tdot_cmd", "value": v}))["type"] == "ack"
                assert (await pilot.request({"type": "slider", "name": "bank_trim", "value": 4.0 * k}))["type"] == "ack"
                await asyncio.sleep(0.3)
                if k == 1:
                    await press(inst, "DUMP")  # in OP: typed at the next frame boundary
            await press(inst, "HOLD")
            held = await wait_mode(inst, "HOLD")
            held_hash = await state_hash(inst)
            held_t = held["t_s"]
            await press(inst, "OP")
            await asyncio.sleep(0.8)
            await press(inst, "HOLD")
            await wait_mode(inst, "HOLD")
            end_t = (await inst.latest())["t_s"]
            parent = (await inst.request({"type": "recordings"}))["runs"][0]["run"]

            # refused, nothing changed
            before = await state_hash(inst)
            for bad, words in (({"type": "rewind", "t_s": end_t + 50.0}, "outside the flown span"),
                               ({"type": "rewind", "t_s": -1.0}, "outside the flown span"),
                               ({"type": "rewind", "t_s": "3"}, "t_s"),
                               ({"type": "rewind"}, "t_s")):
                r = await inst.request(bad)
                assert r["type"] == "error" and words in r["reason"], (bad, r)
            r = await pilot.request({"type": "rewind", "t_s": 1.0})
            assert r["type"] == "error" and "instructor" in r["reason"], r
            r = await inst.request({"type": "takeover_replay"})
            assert r["type"] == "error" and "no replay" in r["reason"], r
            assert await state_hash(inst) == before

            # rewind to the instructor's DUMP instant: its hash
            journal = _journal(srv.runs_dir / parent / "journal.jsonl")
            dump = next(e for e in journal if e["type"] == "dump" and not e["periodic"])
            r = await inst.request({"type": "rewind", "t_s": dump["t_s"]})
            assert r["type"] == "ack", r
            assert r["result"]["mode"] == "HOLD" and r["result"]["tick"] == dump["tick"]
            assert await state_hash(inst) == dump["state_sha256"]
            parent_bytes = {f.name: f.read_bytes() for f in (srv.runs_dir / parent).iterdir()}
            assert "telemetry.parquet" in parent_bytes  # the parent was closed: its files written
            st = await _status(inst, lambda s: (s.get("branch") or {}).get("parent") == parent)
            assert st["branch"]["fork_t_s"] == dump["t_s"] and st["rewinding"] is None and st["mode"] == "HOLD"
            seen = inst.rewinding_seen  # pushed while the core re-flew: the instant, with the progress
            assert seen and seen[0]["t_s"] == dump["t_s"] and all(0.0 <= p["progress"] <= 1.0 for p in seen)

            # again, to the instant held at (between DUMPs): the hash the session had there
            r = await inst.request({"type": "rewind", "t_s": held_t})
            assert r["type"] == "ack" and r["result"]["t_s"] == held_t, r
            assert await state_hash(inst) == held_hash

            # fly out with other inputs: a new branch
            await press(inst, "OP")
            await wait_mode(inst, "OP")
            assert (await pilot.request({"type": "slider", "name": "tdot_cmd", "value": -4.0}))["type"] == "ack"
            st = await _status(inst, lambda s: (s.get("branch") or {}).get("recording"))
            branch = st["branch"]["id"]
            await asyncio.sleep(0.6)
            # rewound while flying: the branch's recording is closed there, the session stands in HOLD
            now = (await inst.latest())["t_s"]
            goal = round((held_t + now) / 2, 1)
            r = await inst.request({"type": "rewind", "t_s": goal})
            assert r["type"] == "ack" and r["result"]["mode"] == "HOLD" and goal <= r["result"]["t_s"] < goal + 1.0, r
            assert r["result"]["branch"]["parent"] == branch
            await wait_mode(inst, "HOLD")
            rec = await inst.request({"type": "recordings"})
            tree = {r["run"]: r for r in rec["tree"]}
            assert [c["run"] for c in tree[parent]["children"]] == [branch]
            assert "telemetry.csv" in tree[parent]["children"][0]["files"]

            # take control of a replay of the parent, halfway
            assert (await inst.request({"type": "replay", "run": parent, "time_scale": 20}))["type"] == "ack"
            r = await inst.request({"type": "replay", "seek_s": held_t / 2})
            assert r["type"] == "ack", r
            r = await inst.request({"type": "rewind", "t_s": 1.0})
            assert r["type"] == "error" and "refused in a replay" in r["reason"], r
            r = await inst.request({"type": "takeover_replay"})
            assert r["type"] == "ack" and r["result"]["mode"] == "HOLD", r
            assert r["result"]["branch"]["parent"] == parent
            await press(inst, "OP")
            await asyncio.sleep(0.3)
            await press(inst, "HOLD")
            await pilot.close()
            await inst.close()
            return parent, branch, parent_bytes

        parent, branch, parent_bytes = run(go())
    finally:
        assert srv.stop() == 0
    runs = srv.runs_dir
    assert {f.name: f.read_bytes() for f in (runs / parent).iterdir()} == parent_bytes
    header = _journal(runs / branch / "journal.jsonl")[0]
    assert header["branch"]["parent"] == parent
    for run_dir in sorted(runs.iterdir()):
        r = replay(run_dir / "journal.jsonl", tmp_path / "replayed" / run_dir.name)  # raises at a mismatch
        assert r.dumps_verified >= 1, (run_dir, r)
        assert r.problem is None or r.problem.startswith("journal has no end record"), (run_dir, r)
        forks = [e for e in _journal(run_dir / "journal.jsonl") if e["type"] == "fork"]
        assert len(forks) == (run_dir.name != parent), run_dir  # each branch re-flew its fork's hash
    assert len(list(runs.iterdir())) == 3  # the parent, its branch, the replay's branch
