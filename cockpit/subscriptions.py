"""Per-client telemetry subscriptions: the server as a variable server (NASA Trick's var_add /
var_cycle), so that a client asking for three channels at 10 Hz gets that, not all 51 at ~80 Hz.

A client without a subscription gets the default stream (every channel of every published frame:
what the pages rely on). ``subscribe`` (cockpit/protocol.py ``Subscribe``) sets the channel list
(``channels``), adds to it (``add``, var_add), sets the rate (``rate_hz``, var_cycle) or returns to
the default (``all``). Every subscribed message is cut from ONE published frame, so its values
are from the same instant, and keeps ``t_s``, ``mode``, ``seq`` and ``wall_s``.

The rate is decimated in **wall time**, on the publication clock (each frame's ``wall_s``): a
subscriber's rate is a bandwidth and display budget, a number of messages per second of the
clock it reads them by. In simulated time it could not work at all: at 20x, 10 Hz of simulated
time would be 200 messages a second (more than the ~80 published), and in HOLD or IC, where
simulated time stands still, a subscriber would get nothing and never see the mode change. The
flight's values per second of simulated time are the recording's job (GET /api/history).
Frames are taken on a fixed grid of period 1/rate_hz (the first published frame at or after
each due time), so the average rate is exact as long as frames are published; a subscriber can
get at most every published frame (~80 Hz in OP, 20 Hz out of OP).
"""

from __future__ import annotations

import math

from cockpit import protocol as P


class Subscription:
    """One client's channels (None: all) and period (None: every frame), and its next due time."""

    def __init__(self):
        self.channels: tuple | None = None
        self.period_s: float | None = None
        self.next_due = -math.inf

    def apply(self, msg: P.Subscribe) -> dict:
        """The subscribe message's change (var_add adds, channels replaces) -> the ack's result."""
        fresh = self.is_default
        if msg.all:
            self.channels, self.period_s = None, None
        if msg.channels is not None:
            self.channels = _unique(msg.channels)
        if msg.add is not None:
            if self.channels is not None:
                self.channels = _unique(self.channels + tuple(msg.add))
            elif fresh:  # var_add on a client that had the default stream: its list starts here
                self.channels = _unique(msg.add)
            # else: every channel at a rate already: adding one changes nothing
        if msg.rate_hz is not None:
            self.period_s = 1.0 / msg.rate_hz
        self.next_due = -math.inf  # the next published frame goes out at once
        return self.describe()

    @property
    def is_default(self) -> bool:
        return self.channels is None and self.period_s is None

    def describe(self) -> dict:
        return {"channels": None if self.channels is None else list(self.channels),
                "rate_hz": None if self.period_s is None else 1.0 / self.period_s, "clock": "wall"}

    def due(self, wall_s: float) -> bool:
        """Is the frame published at ``wall_s`` this subscriber's? (advances the grid)"""
        if self.period_s is None:
            return True
        if wall_s < self.next_due:
            return False
        if self.next_due == -math.inf:  # the first frame anchors the grid
            self.next_due = wall_s
        # the next grid time after this frame: the grid keeps its phase, so a stall shorter than a
        # period costs nothing, and the slots of a longer one, which no frame could fill, are not
        # made up afterwards (no burst)
        self.next_due += (math.floor((wall_s - self.next_due) / self.period_s) + 1) * self.period_s
        return True


def _unique(names) -> tuple:
    return tuple(dict.fromkeys(names))


def fan_out_telemetry(frame: dict, clients) -> int:
    """Put one published frame into each client's telemetry mailbox, as that client subscribed;
    each distinct channel list is encoded once per frame. Returns the messages put."""
    texts: dict = {}
    wall_s = frame.get("wall_s", 0.0)
    put = 0
    for c in clients:
        sub = getattr(c, "subscription", None)
        if sub is not None and not sub.due(wall_s):
            continue
        channels = None if sub is None else sub.channels
        text = texts.get(channels)
        if text is None:
            text = texts[channels] = P.telemetry_text(frame, channels)
        c.put_telemetry(text)
        put += 1
    return put


def subscribe(client, msg: P.Subscribe) -> dict:
    """A client's subscribe message: change (or create) its subscription; the frame waiting in its
    mailbox (cut for the old one) is dropped, so every telemetry message after the ack is the new
    subscription's."""
    sub = getattr(client, "subscription", None) or Subscription()
    result = sub.apply(msg)
    client.subscription = None if sub.is_default else sub
    client.telemetry = None
    return result


__all__ = ["Subscription", "fan_out_telemetry", "subscribe"]
