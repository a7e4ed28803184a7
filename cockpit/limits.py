"""Bounds on what one client can make the server do, by construction rather than by hope.

* ``RateLimit``: a token bucket per connection (``rate_per_s`` sustained, ``burst`` at once).
  A message past it is dropped before it is parsed; the client is told with one ``error`` (how
  many were dropped) at most once a second, so a flood costs the server a counter, not a reply
  per message. A connection that keeps sending ``FLOOD_FACTOR`` times its limit for a whole
  report period is a flood, not a busy page: it is closed (1008), so the reading of its frames
  stops costing the server's loop anything.
* ``InputCoalescer``: the pilot's inputs (sliders and the auto/manual switch) are kept as the
  newest value per input; one task hands what is pending to the core at most once per frame
  period (of wall time: DLT / time scale), in one command. A message replaced before it reached
  the core is answered ``{"superseded": true}``; the newest gets the core's answer. So the core's
  command queue and the journal see at most one value per input per frame, however fast a
  client sends (the executive also keeps only the newest queued value per input, between two
  frame boundaries: sim_core/executive.py).
"""

from __future__ import annotations

import asyncio
import time

DEFAULT_RATE_PER_S = 200.0  # a page sends at most ~45 messages a second (two sliders at 20 Hz, pings)
DEFAULT_BURST = 400
REPORT_EVERY_S = 1.0
FLOOD_FACTOR = 5.0  # dropped messages a second, in multiples of the limit, that close a connection
MIN_FLUSH_S = 0.05  # the shortest frame period in wall time (DLT 1 s at 20x)


class RateLimit:
    """Token bucket: ``allow()`` takes one token or returns False. ``rate_per_s <= 0``: no limit."""

    def __init__(self, rate_per_s: float = DEFAULT_RATE_PER_S, burst: float = DEFAULT_BURST, clock=time.monotonic):
        self.rate, self.burst, self.clock = float(rate_per_s), float(burst), clock
        self.tokens = self.burst
        self.t = clock()
        self.dropped = 0  # since the last report
        self.dropped_total = 0
        self._reported_at = -1e9
        self.flood = False  # set by report_due: FLOOD_FACTOR x the limit dropped over a whole period

    def allow(self) -> bool:
        if self.rate <= 0:
            return True
        now = self.clock()
        self.tokens = min(self.burst, self.tokens + (now - self.t) * self.rate)
        self.t = now
        if self.tokens >= 1.0:
            self.tokens -= 1.0
            return True
        self.dropped += 1
        self.dropped_total += 1
        return False

    def report_due(self) -> int:
        """After a refused message: the count to report now (and reset), or 0 while the last
        report is younger than REPORT_EVERY_S. Sets ``flood`` when the messages dropped since
        the last report came at FLOOD_FACTOR times the limit or more (over at most the last
        two periods: a pause in between is no flood)."""
        now = self.clock()
        window = now - self._reported_at
        if window < REPORT_EVERY_S:
            return 0
        self._reported_at = now
        n, self.dropped = self.dropped, 0
        self.flood = window <= 2 * REPORT_EVERY_S and n >= FLOOD_FACTOR * self.rate * window
        return n


class InputCoalescer:
    """The newest pending value per input, flushed by one task (see the module docstring).

    ``apply(items)`` is awaited with ``[(kind, name, value), ...]`` (one per input, in the order
    they were last set) and returns one ``(ok, result_or_exception)`` per item; ``reply(client,
    msg_id, kind, ok, result)`` answers a sender; ``period_s()`` is the present frame period in
    wall time."""

    def __init__(self, apply, reply, period_s):
        self.apply, self.reply, self.period_s = apply, reply, period_s
        self.pending: dict = {}  # (kind, name) -> (value, client, msg_id)
        self.superseded = 0
        self.flushes = 0
        self._wake = asyncio.Event()
        self._task: asyncio.Task | None = None

    def start(self):
        self._task = asyncio.create_task(self._run(), name="input-coalescer")

    async def stop(self):
        if self._task is not None:
            self._task.cancel()
            try:
                await self._task
            except (asyncio.CancelledError, Exception):
                pass

    def put(self, kind: str, name: str, value, client, msg_id):
        key = (kind, name)
        old = self.pending.pop(key, None)  # pop then set: the order is that of the newest values
        if old is not None:
            self.superseded += 1
            self.reply(old[1], old[2], kind, True, {"superseded": True, "queued": False})
        self.pending[key] = (value, client, msg_id)
        self._wake.set()

    async def _run(self):
        while True:
            await self._wake.wait()
            self._wake.clear()
            batch, self.pending = self.pending, {}
            if not batch:
                continue
            items = [(kind, name, value) for (kind, name), (value, _, _) in batch.items()]
            try:
                results = await self.apply(items)
            except Exception as exc:  # the core did not answer: every sender is told
                results = [(False, exc)] * len(items)
            self.flushes += 1
            for ((kind, _), (_, client, mid)), (ok, result) in zip(batch.items(), results):
                self.reply(client, mid, kind, ok, result)
            await asyncio.sleep(max(MIN_FLUSH_S, self.period_s()))


__all__ = ["DEFAULT_BURST", "DEFAULT_RATE_PER_S", "FLOOD_FACTOR", "InputCoalescer", "RateLimit"]
