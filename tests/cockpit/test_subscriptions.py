"""The pieces under the client, without a server: the subscription's decimation grid and its
var_add / var_cycle semantics, the subscribed telemetry message, the DUMP print-out read back."""

import math

import numpy as np
import pytest

from cockpit import protocol as P
from cockpit.subscriptions import Subscription, fan_out_telemetry
from sim_core import printout
from sim_core import variables as C


def sub_msg(**kw) -> P.Subscribe:
    return P.Subscribe(type="subscribe", **kw)


def test_decimation_takes_one_frame_per_period_on_a_fixed_grid():
    s = Subscription()
    s.apply(sub_msg(channels=["h_ft"], rate_hz=10.0))
    rng = np.random.default_rng(7)
    # 80 Hz publication with up to 3 ms of jitter, for 60 s
    walls = np.arange(0.0, 60.0, 0.0125) + rng.uniform(0.0, 0.003, 4800)
    taken = [w for w in walls if s.due(w)]
    assert len(taken) in (600, 601)  # 60 s at 10 Hz: the grid keeps the average exact
    gaps = np.diff(taken)
    assert gaps.min() > 0.1 - 0.0125 - 0.003 and gaps.max() < 0.1 + 0.0125 + 0.003
    # and publication jitter up to a whole period (a loaded host) costs no frame either
    s2 = Subscription()
    s2.apply(sub_msg(rate_hz=10.0))
    late = np.sort(np.arange(0.0, 60.0, 0.0125) + rng.uniform(0.0, 0.09, 4800))
    assert len([w for w in late if s2.due(w)]) in (600, 601)


def test_a_stall_keeps_the_grid_without_a_burst():
    s = Subscription()
    s.apply(sub_msg(rate_hz=10.0))
    before = np.arange(0.0, 1.0, 0.0125)
    after = 1.83 + np.arange(0.0, 1.0, 0.0125)  # 0.83 s without frames, then 80 Hz again
    taken = np.array([w for w in np.concatenate([before, after]) if s.due(w)])
    late = taken[taken >= 1.83]
    assert late[0] == pytest.approx(1.83)  # the first frame after the stall goes at once
    assert late[1] == pytest.approx(1.9, abs=0.0125 + 1e-9)  # then the grid's own phase (0, 0.1, 0.2 ...)
    assert np.diff(late).min() > 0.0125 - 1e-9  # no catch-up of the slots the stall missed
    assert len(late) == 11  # frames 1.83 .. 2.805: the 1.83 one, then one per grid time 1.9, 2.0 .. 2.8


def test_var_add_and_var_cycle_semantics():
    s = Subscription()
    assert s.is_default
    assert s.apply(sub_msg(add=["q_dps", "h_ft"]))["channels"] == ["q_dps", "h_ft"]  # a fresh client: the list starts
    assert s.apply(sub_msg(add=["h_ft", "v_fps"]))["channels"] == ["q_dps", "h_ft", "v_fps"]  # no duplicates
    r = s.apply(sub_msg(rate_hz=4.0))
    assert r["channels"] == ["q_dps", "h_ft", "v_fps"] and r["rate_hz"] == 4.0 and r["clock"] == "wall"
    assert s.apply(sub_msg(channels=["alpha_deg"]))["channels"] == ["alpha_deg"]  # replaces, keeps the rate
    assert s.period_s == 0.25
    assert s.apply(sub_msg(all=True)) == {"channels": None, "rate_hz": None, "clock": "wall"} and s.is_default
    s.apply(sub_msg(rate_hz=2.0))  # every channel at 2 Hz: adding one changes nothing
    assert s.apply(sub_msg(add=["h_ft"]))["channels"] is None


def test_subscribed_message_is_cut_from_one_frame_and_shared():
    row = np.arange(float(C.N_CHANNELS))
    row[C.CH_V_FPS] = math.nan
    frame = {"row": row, "t_s": 12.25, "mode": "OP", "seq": 9, "wall_s": 3.5}

    class Box:
        def __init__(self, sub):
            self.subscription, self.telemetry = sub, None

        def put_telemetry(self, text):
            self.telemetry = text

    a, b, full = Subscription(), Subscription(), None
    a.apply(sub_msg(channels=["h_ft", "v_fps"], rate_hz=10.0))
    b.apply(sub_msg(channels=["h_ft", "v_fps"]))
    boxes = [Box(a), Box(b), Box(full)]
    assert fan_out_telemetry(frame, boxes) == 3
    assert boxes[0].telemetry is boxes[1].telemetry  # one encoding per channel list per frame
    assert boxes[0].telemetry == '{"type":"telemetry","t_s":12.25,"mode":"OP","h_ft":3.0,"v_fps":null,"seq":9,"wall_s":3.5}'
    assert boxes[2].telemetry == P.telemetry_text(frame) and '"q_dps":36.0' in boxes[2].telemetry
    boxes[0].telemetry = None
    assert fan_out_telemetry({**frame, "wall_s": 3.55}, boxes[:1]) == 0  # not due for 0.1 s


@pytest.mark.parametrize("seed", range(5))
def test_dump_listing_reads_back_within_its_printed_digits(seed):
    rng = np.random.default_rng(seed)
    row = rng.normal(size=C.N_CHANNELS) * 10.0 ** rng.integers(-3, 6, C.N_CHANNELS)
    row[C.CH_QBAR_PSF] = 1e12  # does not fit F12.4: asterisks (so may others of the random row)
    row[C.CH_NZ_G] = math.nan
    lines = printout.dump_listing(row, 41, 123456, "HOLD", False) + printout.dump_listing(row, 42, 7, "OP", True)
    first, second = printout.parse_dumps(["EVENT 0 AT T = 1.0 SEC: DUMP", *lines])
    assert (first["kind"], first["frame"], first["tick"], first["mode"]) == ("dump", 41, 123456, "HOLD")
    assert (second["kind"], second["mode"]) == ("periodic", "OP")
    for name, got in first["values"].items():
        want = row[C.CHANNEL_NAMES.index(name)]
        fmt = C.BY_NAME[name].print_format
        digits = int(fmt.split(".")[1])
        if name in ("qbar_psf", "nz_g") or "*" in printout.format_value(want, fmt):  # NaN, or it did not fit
            assert math.isnan(got), (name, got)
        else:
            assert abs(got - want) <= 0.5 * 10.0 ** -digits * 1.0001, (name, got, want)


def test_bad_subscriptions_are_refused_per_field():
    for text, field in (('{"type":"subscribe","channels":["h_ft","nope"]}', "channels.1"),
                        ('{"type":"subscribe","rate_hz":0}', "rate_hz"),
                        ('{"type":"subscribe","rate_hz":true}', "rate_hz"),
                        ('{"type":"subscribe","rate_hz":5000}', "rate_hz"),
                        ('{"type":"subscribe","channels":"h_ft"}', "channels"),
                        ('{"type":"subscribe","all":true,"rate_hz":2}', "message"),
                        ('{"type":"subscribe"}', "message"),
                        ('{"type":"subscribe","channel":["h_ft"]}', "channel")):
        with pytest.raises(P.ProtocolError) as e:
            P.parse_client_message(text)
        assert field in e.value.fields, (text, e.value.fields)
