"""Keyframes and forks (sim_core.keyframes, sim_core.branching) on the short hybrid entry: a
keyframe restored and flown forward in fast time stands at the original flight's state hash to
the bit, at DUMP instants and between them, with pilot inputs on the way; a keyframe whose asset
files changed is refused; a branch's journal replays alone through its fork, and an input applied
at a periodic DUMP's boundary replays before that DUMP (as it was flown)."""

import shutil

import pytest

from sim_core.branching import BranchError, ForkSource, fork, start_recording
from sim_core.executive import Executive
from sim_core.keyframes import KeyframeError, KeyframeStore, capture, restore
from sim_core.recorder import Recorder, read_journal
from sim_core.replay import replay
from sim_core.scenario import ASSETS_DIR, scenario_from_dict
from tests.executive.common import doc, scenario, ticks

FRAME = 64000  # 1 s frames at 20x


def _fly_original(tmp_path, sc):
    """The short entry with pilot inputs mid-frame (applied at the next boundary), periodic DUMPs
    every 2 s, keyframes every 3 s; the state hash at chosen boundaries, taken on arrival."""
    rec = Recorder(tmp_path / "parent", sc)
    ex = Executive(sc, rec, keep_journal=False)
    ex.keyframes = KeyframeStore(3.0)
    hashes = {}
    ex.press("OP")
    ex.set_control("manual")
    k = 0
    for t, moved in ((1.5, True), (4.25, True), (5.0, False), (6.5, True), (8.0, False), (9.75, True),
                     (11.0, False), (13.5, True), (16.0, False)):
        if moved:
            ex.advance(ticks(t))  # mid-frame: the inputs wait for the boundary
            ex.set_input("tdot_cmd_R_s", 2.0 - k)
            ex.set_input("bank_trim_deg", 3.0 * k)
            k += 1
            ex.advance(ex.boundary_at_or_after(ex.tick))  # arrives there and services it (inputs, DUMP)
        else:
            ex.advance_until(ticks(t))
        hashes[ex.tick] = ex.state_hash()[0]
    return ex, rec, hashes


def _source(tmp_path, ex, run="parent"):
    header, entries, _ = read_journal(tmp_path / run / "journal.jsonl")
    return ForkSource(run=run, header=header, entries=entries, end_tick=ex.tick, telemetry=ex.telemetry(),
                      listing=ex.listing, keyframes=ex.keyframes)


def test_fork_reproduces_the_state_hash_at_dump_and_other_instants(tmp_path):
    sc = scenario(dump_interval_s=2.0)
    ex, rec, hashes = _fly_original(tmp_path, sc)
    rec.close()
    src = _source(tmp_path, ex)
    assert len(ex.keyframes) >= 5  # every 3 s of the 16 s flown (and the first boundary)
    dumps = [e for e in src.entries if e["type"] == "dump"]
    assert len(dumps) >= 8
    checked = 0
    for tick, digest in hashes.items():
        fk = fork(src, tick / 64000)
        assert fk.executive.tick == tick and fk.record["parent_state_sha256"] == digest, tick
        assert fk.executive.mode.name == "HOLD"
        checked += 1
    for d in dumps[1:6]:  # a DUMP instant: its own hash (inputs applied there before it, as flown)
        fk = fork(src, d["t_s"])
        assert fk.record["parent_state_sha256"] == d["state_sha256"], d["t_s"]
        assert fk.keyframe_t_s is not None and fk.keyframe_t_s <= d["t_s"]
    # an instant between boundaries stands at the next boundary
    fk = fork(src, 6.3)
    assert fk.executive.tick == 7 * FRAME and fk.executive.mode.name == "HOLD"
    # without keyframes (from the journal's start) the same hash
    bare = ForkSource(run="parent", header=src.header, entries=src.entries, end_tick=src.end_tick)
    assert fork(bare, 11.0).record["parent_state_sha256"] == hashes[11 * FRAME]
    assert checked == len(hashes) == 8  # 4.25 s and 5 s meet at one boundary


def test_bad_instants_are_refused(tmp_path):
    sc = scenario(dump_interval_s=2.0)
    ex, rec, _ = _fly_original(tmp_path, sc)
    rec.close()
    src = _source(tmp_path, ex)
    for bad, words in ((-1.0, "outside the flown span"), (16.5, "outside the flown span"),
                       (float("nan"), "finite"), ("3", "finite"), (True, "finite")):
        with pytest.raises(BranchError, match=words):
            fork(src, bad)
    fresh = Executive(sc)
    with pytest.raises(BranchError, match="nothing flown"):
        fork(ForkSource(run=None, header={"scenario": sc.source}, entries=[], end_tick=0), 0.0)
    assert fresh.tick == 0


def test_keyframe_refused_when_an_asset_file_changed(tmp_path):
    vehicle = tmp_path / "glider.toml"
    shutil.copy(ASSETS_DIR / "vehicles" / "trfcs_glider.toml", vehicle)
    d = doc()
    d["vehicle"] = {"file": str(vehicle)}
    sc = scenario_from_dict(d)
    ex = Executive(sc)
    ex.press("OP")
    ex.advance_until(ticks(3.0))
    kf = capture(ex)
    again = restore(kf, ex.telemetry(), ex.listing)
    assert again.state_hash()[0] == ex.state_hash()[0]  # restored to the bit
    vehicle.write_text(vehicle.read_text() + "\n# edited\n")
    with pytest.raises(KeyframeError, match="asset files changed"):
        restore(kf, ex.telemetry(), ex.listing)


def test_branch_journal_replays_alone_through_the_fork(tmp_path):
    sc = scenario(dump_interval_s=2.0)
    ex, rec, _ = _fly_original(tmp_path, sc)
    ex.run_to_end()
    rec.close()
    parent_bytes = (tmp_path / "parent" / "journal.jsonl").read_bytes()
    src = _source(tmp_path, ex)
    fk = fork(src, 8.0)
    bx = fk.executive
    brec = start_recording(fk, tmp_path / "branch")
    bx.press("OP")
    bx.advance(ticks(9.5))
    bx.set_input("tdot_cmd_R_s", -4.0)  # other inputs than the parent's
    bx.run_to_end()
    brec.close()
    header, entries, _ = read_journal(tmp_path / "branch" / "journal.jsonl")
    assert header["branch"]["parent"] == "parent" and header["branch"]["fork_tick"] == 8 * FRAME
    assert [e["type"] for e in entries[fk.index:fk.index + 2]] == ["fork", "button"]
    r = replay(tmp_path / "branch" / "journal.jsonl", tmp_path / "replayed")
    assert r.complete and r.dumps_verified >= 8
    assert r.executive.state_hash()[0] == bx.state_hash()[0]
    assert r.executive.state_hash()[0] != ex.state_hash()[0]  # the branch flew otherwise
    assert (tmp_path / "parent" / "journal.jsonl").read_bytes() == parent_bytes
    assert replay(tmp_path / "parent" / "journal.jsonl").complete


def test_the_digital_section_alone_forks_to_the_same_hash(tmp_path):
    """run.model = "3dof" (no analog section): its keyframes restore the digital adapter's tick,
    frame length and report flag too."""
    from tests.executive.common import SHORT_3DOF

    sc = scenario(SHORT_3DOF, dump_interval_s=2.0)
    rec = Recorder(tmp_path / "parent", sc)
    ex = Executive(sc, rec, keep_journal=False)
    ex.keyframes = KeyframeStore(3.0)
    ex.press("OP")
    ex.advance_until(ticks(7.0))
    digest, tick = ex.state_hash()[0], ex.tick
    ex.advance_until(ticks(15.0))
    rec.close()
    fk = fork(_source(tmp_path, ex), 7.0)
    assert fk.keyframe_t_s == 6.0 and fk.executive.tick == tick and fk.record["parent_state_sha256"] == digest
