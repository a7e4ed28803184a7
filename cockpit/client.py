"""A Python client for live sessions of the cockpit server (docs/client.md; the wire protocol:
docs/protocol.md).

``AsyncClient`` is the client, on asyncio and the ``websockets`` library: one reader task sorts
what the server sends (replies matched to their request by ``id``, telemetry, status, the
teletype, events) and wakes whoever waits for it. ``Client`` is the same client for plain
scripts and notebooks: it runs an ``AsyncClient`` on an event loop in a private thread and
blocks on each call, so the two cannot drift apart (no logic of its own).

    with Client("http://127.0.0.1:8000/instructor?token=...") as c:
        c.time_scale(20)
        c.press("OP")
        for frame in c.subscribe(["h_ft", "v_fps"], rate_hz=10):
            ...

Commands return the ``result`` of the server's ``ack`` or raise ``CommandRefused`` (its
``reason`` and per-field ``fields``); waits raise ``WaitTimeout``; a connection the server
refuses raises ``ConnectionFailed``. All are ``ClientError``.
"""

from __future__ import annotations

import asyncio
import collections
import functools
import json
import math
import threading
import time
import urllib.error
import urllib.parse
import urllib.request

import numpy as np
import websockets

from sim_core import printout as _printout

REPLY_TYPES = ("ack", "error", "recordings", "pong")
ROLES = ("observer", "pilot", "instructor")


class ClientError(Exception):
    """Anything the client or the server refused."""


class CommandRefused(ClientError):
    """The server answered a command (or an HTTP request) with an error: ``reason`` is its
    sentence, ``fields`` its per-field messages (a TIC's bad values), ``reply`` the whole answer."""

    def __init__(self, reason: str, fields: dict | None = None, reply: dict | None = None, status: int | None = None):
        super().__init__(reason if not fields else f"{reason} (fields: {', '.join(fields)})")
        self.reason = reason
        self.fields = dict(fields or {})
        self.reply = reply or {}
        self.status = status  # the HTTP status of a refused HTTP request


class ConnectionFailed(ClientError):
    """The server refused the connection (role, token, Origin, Host) or closed it."""

    def __init__(self, reason: str, code: int | None = None):
        super().__init__(reason)
        self.reason, self.code = reason, code


class WaitTimeout(ClientError, TimeoutError):
    """A wait (reply, frame, mode, DUMP) did not end in time."""


def endpoints(url: str, role: str | None = None, token: str | None = None) -> tuple[str, str, str, str | None]:
    """(websocket URL, HTTP base, role, token) from any of the server's addresses: the base
    (``http://127.0.0.1:8000``), the instructor's page URL as ``serve`` prints it (its token and
    role are taken from it) or the websocket itself (``ws://…/ws?role=…&token=…``)."""
    u = urllib.parse.urlsplit(url)
    if u.scheme not in ("http", "https", "ws", "wss") or not u.netloc:
        raise ValueError(f"{url!r}: not an http(s):// or ws(s):// address of the server")
    query = urllib.parse.parse_qs(u.query)
    role = role or (query.get("role") or [None])[0] or ("instructor" if u.path.rstrip("/") == "/instructor" else "observer")
    token = token or (query.get("token") or [None])[0]
    if role not in ROLES:
        raise ValueError(f"role {role!r}: one of {', '.join(ROLES)}")
    secure = u.scheme in ("https", "wss")
    http = f"{'https' if secure else 'http'}://{u.netloc}"
    q = {"role": role} | ({"token": token} if token else {})
    ws = f"{'wss' if secure else 'ws'}://{u.netloc}/ws?{urllib.parse.urlencode(q)}"
    return ws, http, role, token


def _number(v):
    return math.nan if v is None else v


def frame_of(msg: dict, channels=None) -> dict:
    """A telemetry message -> the frame a subscriber sees: ``t_s``, ``mode`` and the channels
    (all those in the message when ``channels`` is None); null (a non-finite value) as NaN."""
    out = {"t_s": msg["t_s"], "mode": msg["mode"]}
    if channels is None:
        channels = [k for k in msg if k not in ("type", "t_s", "mode", "seq", "wall_s")]
    for name in channels:
        if name not in ("t_s", "mode"):
            out[name] = _number(msg.get(name))
    return out


class Subscription:
    """An async iterator of frames (dicts of the subscribed channels plus ``t_s`` and ``mode``,
    every value from one published frame), as the server sends them from the ack on. ``add`` is
    Trick's var_add, ``set_rate`` its var_cycle. Frames wait in a queue of ``max_frames`` (the
    oldest dropped beyond it: ``dropped``); a newer ``subscribe`` ends this one."""

    def __init__(self, client: "AsyncClient", channels, rate_hz, max_frames: int):
        self._client = client
        self.channels = None if channels is None else list(channels)
        self.rate_hz = rate_hz
        self._queue: collections.deque = collections.deque()
        self.max_frames = max_frames
        self.dropped = 0
        self.ended = False

    def _push(self, msg: dict):
        if len(self._queue) >= self.max_frames:
            self._queue.popleft()
            self.dropped += 1
        self._queue.append(frame_of(msg, self.channels))

    def _update(self, result: dict):
        self.channels = result.get("channels")
        self.rate_hz = result.get("rate_hz")

    def __aiter__(self):
        return self

    async def __anext__(self) -> dict:
        if not self._queue and (self.ended or self._client.closed):
            raise StopAsyncIteration
        # the server republishes at least 20 times a second: a long silence is a fault
        timeout = max(10.0, 3.0 / self.rate_hz) if self.rate_hz else 10.0
        try:
            return await self._client._until(lambda: self._queue.popleft() if self._queue else
                                             (StopAsyncIteration if self.ended else None), timeout, "the next frame")
        except ConnectionFailed:
            if self._queue:
                return self._queue.popleft()
            raise StopAsyncIteration from None

    async def next(self, timeout_s: float | None = None) -> dict:
        """The next frame (``WaitTimeout`` after ``timeout_s``)."""
        if timeout_s is None:
            return await self.__anext__()
        return await self._client._until(lambda: self._queue.popleft() if self._queue else None, timeout_s,
                                         "the next frame")

    def pending(self) -> list[dict]:
        """The frames received and not yet taken (taken now)."""
        out = list(self._queue)
        self._queue.clear()
        return out

    async def add(self, channels) -> dict:
        """var_add: more channels in every frame from now on."""
        return await self._client._subscribe_request({"add": list(channels)}, self)

    async def set_rate(self, rate_hz: float) -> dict:
        """var_cycle: the rate (frames per second of wall time) from now on."""
        return await self._client._subscribe_request({"rate_hz": float(rate_hz)}, self)

    async def close(self):
        """Back to the default stream (every channel at every frame); this iterator ends."""
        client = self._client

        def detach(reply):  # in the reader: the default stream's frames are not this iterator's
            if client._subscription is self:
                client._subscription = None

        if not self.ended and not client.closed:
            await client._checked({"type": "subscribe", "all": True}, on_ack=detach)
        self.ended = True


class AsyncClient:
    """The cockpit's websocket client on asyncio. ``url``: any of the server's addresses (see
    ``endpoints``); ``role``: observer (default), pilot or instructor (``token`` needed, or in
    the URL); ``timeout_s``: for replies and the connection; ``connect_kwargs`` go to
    ``websockets.connect`` (e.g. ``origin=``)."""

    def __init__(self, url: str, role: str | None = None, token: str | None = None, *, timeout_s: float = 10.0,
                 max_frames: int = 4096, **connect_kwargs):
        self.ws_url, self.http_base, self.requested_role, self.token = endpoints(url, role, token)
        self.timeout_s = timeout_s
        self.max_frames = max_frames
        self.connect_kwargs = connect_kwargs
        self.ws = None
        self.hello: dict | None = None
        self.last_status: dict | None = None  # the newest status the server pushed (1 Hz)
        self.last_frame: dict | None = None  # the newest telemetry message, as sent
        self.footprint: dict | None = None  # the newest predictor footprint
        self.events: collections.deque = collections.deque(maxlen=1024)  # faults, replay, takeover, errors
        self.bytes_received = 0
        self.messages_received = 0
        self.telemetry_received = 0
        self.telemetry_bytes = 0  # of bytes_received (JSON text is ASCII: characters are bytes)
        self._printouts: list[dict] = []
        self._dumps: list[dict] = []
        self._dump_mark = 0  # wait_dump looks from here (the DUMPs typed since the last command)
        self._ack_seq = 0  # the frame counter at the last reply: wait_until looks at later frames only
        self._pending: dict = {}
        self._watchers: list = []
        self._next_id = 1
        self._reader_task = None
        self._refusal: dict | None = None
        self._subscription: Subscription | None = None
        self.closed = False

    # -- connection --------------------------------------------------------------------------
    async def connect(self) -> "AsyncClient":
        kw = {"max_size": 2**24, "open_timeout": self.timeout_s, **self.connect_kwargs}
        try:
            self.ws = await websockets.connect(self.ws_url, **kw)
        except websockets.InvalidStatus as exc:
            raise ConnectionFailed(f"{self.http_base}: the server refused the connection "
                                   f"(HTTP {exc.response.status_code})") from exc
        except (OSError, asyncio.TimeoutError, websockets.WebSocketException) as exc:
            raise ConnectionFailed(f"{self.http_base}: cannot connect: {exc}") from exc
        self._reader_task = asyncio.create_task(self._reader())
        await self._until(lambda: self.hello, self.timeout_s, "the server's hello")
        return self

    async def close(self):
        if self.ws is not None:
            await self.ws.close()
        if self._reader_task is not None:
            try:
                await asyncio.wait_for(self._reader_task, 5)
            except Exception:
                pass

    async def __aenter__(self):
        return await self.connect()

    async def __aexit__(self, *exc):
        await self.close()

    @property
    def role(self) -> str | None:
        """The role the server gave (a second pilot is demoted to observer: see ``note``)."""
        return None if self.hello is None else self.hello.get("role")

    @property
    def note(self) -> str | None:
        return None if self.hello is None else self.hello.get("note")

    # -- receiving ---------------------------------------------------------------------------
    async def _reader(self):
        try:
            async for text in self.ws:
                self.bytes_received += len(text)
                self.messages_received += 1
                try:
                    m = json.loads(text)
                except ValueError:
                    continue
                if m.get("type") == "telemetry":
                    self.telemetry_bytes += len(text)
                self._dispatch(m)
                self._check_watchers()
        except websockets.ConnectionClosed:
            pass
        finally:
            self.closed = True
            reason = (self._refusal or {}).get("reason") or "the connection is closed"
            code = getattr(self.ws, "close_code", None)
            for fut, _ in self._pending.values():
                if not fut.done():
                    fut.set_exception(ConnectionFailed(reason, code))
            self._pending.clear()
            self._check_watchers(ConnectionFailed(f"{reason} (close code {code})", code))

    def _dispatch(self, m: dict) -> bool:
        """Sort one message; True when it was the reply to one of our requests."""
        kind = m.get("type")
        if kind == "telemetry":
            self.last_frame = m
            self.telemetry_received += 1
            if self._subscription is not None:
                self._subscription._push(m)
            return False
        if kind == "status":
            self.last_status = m
            return False
        mid = m.get("id")
        if kind in REPLY_TYPES and mid is not None and mid in self._pending:
            fut, on_ack = self._pending.pop(mid)
            if kind != "error":
                self._ack_seq = max(self._ack_seq, m.get("seq", self._ack_seq))
                if on_ack is not None:
                    on_ack(m)  # here, in order: the next message is already the new state's
            if not fut.done():
                fut.set_result(m)
            return True
        if kind == "hello":
            self.hello = m
        elif kind == "printout":
            dumps = _printout.parse_dumps(m.get("lines", ()))
            self._printouts.append({"lines": m.get("lines", []), "text": m.get("text", ""),
                                    "source": m.get("source"), "dumps": dumps})
            self._dumps.extend(dumps)
        elif kind == "footprint":
            self.footprint = m
            return False
        elif kind == "error" and self.hello is None:
            self._refusal = m
        self.events.append(m)
        return False

    def _check_watchers(self, closed: Exception | None = None):
        for w in list(self._watchers):
            if w(closed):
                self._watchers.remove(w)

    async def _until(self, check, timeout_s: float, what: str):
        """check() after every message until it returns something (an exception class or
        instance returned is raised); WaitTimeout after timeout_s; ConnectionFailed if closed."""
        loop = asyncio.get_running_loop()
        fut = loop.create_future()

        def watch(closed=None):
            if fut.done():
                return True
            try:
                r = check()
            except Exception as exc:
                fut.set_exception(exc)
                return True
            if r is not None:
                fut.set_result(r)
                return True
            if closed is not None or self.closed:
                reason = (self._refusal or {}).get("reason")
                fut.set_exception(ConnectionFailed(reason or f"{what}: the connection closed",
                                                   getattr(self.ws, "close_code", None)))
                return True
            return False

        if not watch():
            self._watchers.append(watch)
        try:
            r = await asyncio.wait_for(fut, timeout_s)
        except asyncio.TimeoutError:
            raise WaitTimeout(f"{what}: not within {timeout_s:g} s") from None
        finally:
            if watch in self._watchers:
                self._watchers.remove(watch)
        if isinstance(r, type) and issubclass(r, BaseException) or isinstance(r, BaseException):
            raise r
        return r

    # -- requests ----------------------------------------------------------------------------
    async def send(self, msg):
        """Send one message as it is (a dict as JSON; str and bytes untouched), no reply awaited."""
        await self.ws.send(msg if isinstance(msg, (str, bytes)) else json.dumps(msg))

    async def exchange(self, msg: dict, timeout_s: float | None = None, on_ack=None) -> dict:
        """Send ``msg`` with a fresh ``id``; the server's reply to it (ack, error, pong,
        recordings), whatever it is."""
        if self.closed or self.ws is None:
            raise ConnectionFailed("not connected")
        mid = self._next_id
        self._next_id += 1
        fut = asyncio.get_running_loop().create_future()
        self._pending[mid] = (fut, on_ack)
        self._dump_mark = len(self._dumps)
        await self.send({**msg, "id": mid})
        try:
            return await asyncio.wait_for(fut, timeout_s or self.timeout_s)
        except asyncio.TimeoutError:
            raise WaitTimeout(f"{msg.get('type')}: no reply within {timeout_s or self.timeout_s:g} s") from None
        finally:
            self._pending.pop(mid, None)

    async def request(self, msg: dict, timeout_s: float | None = None, on_ack=None) -> dict:
        """Like ``exchange``, but an error reply raises ``CommandRefused``."""
        return await self._checked(msg, timeout_s, on_ack)

    async def _checked(self, msg: dict, timeout_s: float | None = None, on_ack=None) -> dict:
        # what the commands call (a subclass may change ``request``, never this)
        reply = await self.exchange(msg, timeout_s, on_ack)
        if reply.get("type") == "error":
            raise CommandRefused(reply.get("reason", "refused"), reply.get("fields"), reply)
        return reply

    async def _command(self, msg: dict, timeout_s: float | None = None) -> dict:
        return (await self._checked(msg, timeout_s)).get("result", {})

    async def press(self, name: str) -> dict:
        """A pushbutton: IC, TYTI, TRA, DA_TEST, OP, TS, HOLD, DUMP (TIC: ``tic``). Instructor."""
        return await self._command({"type": "button", "name": name})

    async def tic(self, **values) -> dict:
        """New initial conditions (altitude_ft, latitude_deg, longitude_deg, velocity_fps,
        flight_path_deg, heading_deg, optional attitude); refused per field (``fields``)."""
        return await self._command({"type": "tic", "values": values})

    async def slider(self, name: str, value: float) -> dict:
        """``tdot_cmd`` (degR/s) or ``bank_trim`` (deg). The pilot's (the instructor's after a takeover)."""
        return await self._command({"type": "slider", "name": name, "value": float(value)})

    async def control(self, mode: str) -> dict:
        """The TRFCS switch: ``auto`` or ``manual``."""
        return await self._command({"type": "control", "mode": mode})

    async def failure(self, name: str, jet: int | None = None, clear: bool = False) -> dict:
        """Insert (or ``clear``) a failure; the jet failures need ``jet`` 1..6."""
        msg = {"type": "failure", "name": name, "clear": bool(clear)}
        if jet is not None:
            msg["jet"] = jet
        return await self._command(msg)

    async def time_scale(self, value: int) -> dict:
        """1 (real time) or 20."""
        return await self._command({"type": "time_scale", "value": value})

    async def takeover(self, active: bool = True) -> dict:
        """The instructor takes (or returns) the pilot's controls."""
        return await self._command({"type": "takeover", "active": bool(active)})

    async def scenario(self, name: str) -> dict:
        """A new session at IC with a shipped scenario (the present one is finished and recorded)."""
        return await self._command({"type": "scenario", "name": name}, timeout_s=max(30.0, self.timeout_s))

    async def recordings(self) -> list[dict]:
        return (await self._checked({"type": "recordings"}))["runs"]

    async def rewind(self, t_s: float) -> dict:
        """The instructor's rewind: the live session stands in HOLD at ``t_s`` of its flight (OP
        then flies out a branch); the ack's result (t_s, tick, mode, branch, wall_s ...)."""
        return await self._command({"type": "rewind", "t_s": float(t_s)}, timeout_s=max(60.0, self.timeout_s))

    async def takeover_replay(self) -> dict:
        """Take control at the running replay's present instant (a live branch of the recording)."""
        return await self._command({"type": "takeover_replay"}, timeout_s=max(60.0, self.timeout_s))

    async def ping(self) -> float:
        """The round trip, in seconds."""
        t0 = time.perf_counter()
        await self._checked({"type": "ping"})
        return time.perf_counter() - t0

    async def debug(self, action: str) -> dict:
        """The server's test hooks (serve --test-hooks)."""
        return await self._command({"type": "debug", "action": action})

    # -- telemetry ---------------------------------------------------------------------------
    async def subscribe(self, channels=None, rate_hz: float | None = None) -> Subscription:
        """Ask for ``channels`` (None: all) at ``rate_hz`` frames per second of wall time (None:
        every published frame, ~80 Hz in OP); returns the async iterator of frames."""
        sub = Subscription(self, channels, rate_hz, self.max_frames)
        msg = {"channels": list(channels) if channels is not None else None,
               "rate_hz": float(rate_hz) if rate_hz is not None else None}
        msg = {k: v for k, v in msg.items() if v is not None} or {"all": True}
        await self._subscribe_request(msg, sub)
        return sub

    async def _subscribe_request(self, fields: dict, sub: Subscription) -> dict:
        def on_ack(reply):  # in the reader: the frames after this ack are the new subscription's
            if self._subscription is not sub and self._subscription is not None:
                self._subscription.ended = True
            sub._update(reply["result"])
            self._subscription = sub

        return (await self._checked({"type": "subscribe", **fields}, on_ack=on_ack))["result"]

    async def wait_until(self, t_s: float | None = None, mode=None, timeout_s: float = 60.0) -> dict:
        """The first frame, published after the last command's reply, at or past simulated time
        ``t_s`` and/or in ``mode`` (a name or a collection of names). Raises ``ClientError`` if
        the entry ends (END) short of ``t_s``, ``WaitTimeout`` after ``timeout_s``."""
        if t_s is None and mode is None:
            raise ValueError("wait_until: give t_s or mode")
        modes = None if mode is None else ({mode} if isinstance(mode, str) else set(mode))
        seq0 = self._ack_seq

        def check():
            m = self.last_frame
            if m is None or m.get("seq", 0) <= seq0:
                return None
            t_ok = t_s is None or m["t_s"] >= t_s - 1e-9
            if t_ok and (modes is None or m["mode"] in modes):
                return frame_of(m, None)
            if not t_ok and m["mode"] == "END" and (modes is None or "END" not in modes):
                return ClientError(f"wait_until: the entry ended at t = {m['t_s']:g} s, before t = {t_s:g} s")
            return None

        what = " and ".join(x for x in (t_s is not None and f"t_s >= {t_s:g}", modes and f"mode in {sorted(modes)}")
                            if x)
        return await self._until(check, timeout_s, f"wait_until({what})")

    # -- the teletype ------------------------------------------------------------------------
    def printouts(self) -> list[dict]:
        """Every print-out received on this connection: ``{lines, text, source, dumps}``, each
        DUMP (and the results' final values) parsed by channel name (sim_core.printout)."""
        return list(self._printouts)

    def dumps(self) -> list[dict]:
        """Every DUMP parsed so far: ``{kind: dump | periodic | final, frame, tick, mode, values}``."""
        return list(self._dumps)

    async def wait_dump(self, kind=("dump",), timeout_s: float = 10.0) -> dict:
        """The first DUMP of ``kind`` typed since the last command was sent (a DUMP pressed in OP
        is typed at the next frame boundary); ``kind=None`` for any (periodic, final values)."""
        kinds = None if kind is None else ({kind} if isinstance(kind, str) else set(kind))

        def check():
            while self._dump_mark < len(self._dumps):
                d = self._dumps[self._dump_mark]
                self._dump_mark += 1
                if kinds is None or d["kind"] in kinds:
                    return d
            return None

        return await self._until(check, timeout_s, "a DUMP")

    # -- HTTP --------------------------------------------------------------------------------
    def _get(self, path: str, params: dict | None = None) -> dict:
        url = self.http_base + path + ("?" + urllib.parse.urlencode(params) if params else "")
        try:
            with urllib.request.urlopen(url, timeout=max(30.0, self.timeout_s)) as r:
                return json.loads(r.read())
        except urllib.error.HTTPError as exc:
            try:
                body = json.loads(exc.read())
            except ValueError:
                body = {}
            reason = body.get("reason") or body.get("detail") or f"HTTP {exc.code}"
            raise CommandRefused(reason, body.get("fields"), body, status=exc.code) from None
        except urllib.error.URLError as exc:
            raise ConnectionFailed(f"{url}: {exc.reason}") from None

    async def status(self) -> dict:
        """The server's status (GET /api/status): the last one it published, at most ~1 s old."""
        return await asyncio.to_thread(self._get, "/api/status")

    async def history(self, channels=None, start_s: float = 0.0, end_s: float | None = None, flight: int = -1,
                      as_pandas: bool = False):
        """The live recording so far (GET /api/history): one row per digital frame flown, of
        flight ``flight`` (-1: the present one; each IC / TIC starts another), ``start_s <= t_s
        <= end_s``; ``t_s`` first, then ``channels`` (None: all). A numpy structured array
        (float64 fields, ``mode`` as text), or a pandas DataFrame with ``as_pandas=True``
        (pandas: the ``client`` extra)."""
        params = {"start_s": repr(float(start_s)), "flight": str(int(flight))}
        if channels is not None:
            params["channels"] = ",".join(channels)
        if end_s is not None:
            params["end_s"] = repr(float(end_s))
        body = await asyncio.to_thread(self._get, "/api/history", params)
        return history_array(body, as_pandas)


def history_array(body: dict, as_pandas: bool = False):
    """A /api/history answer -> a numpy structured array (or a pandas DataFrame)."""
    cols = body["columns"]
    if as_pandas:
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("history(as_pandas=True) needs pandas: pip install 'trfcs-sim[client]'") from None
        return pd.DataFrame({name: (cols[name] if name == "mode" else np.array([_number(v) for v in cols[name]],
                                                                              dtype=float))
                             for name in body["channels"]})
    dtype = [(name, "U8" if name == "mode" else "f8") for name in body["channels"]]
    out = np.empty(body["rows"], dtype=dtype)
    for name in body["channels"]:
        out[name] = cols[name] if name == "mode" else [_number(v) for v in cols[name]]
    return out


# ------------------------------------------------------------------------------ the sync twin


class SyncSubscription:
    """``Subscription`` for ``Client``: a plain iterator of frames."""

    def __init__(self, client: "Client", sub: Subscription):
        self._client, self._sub = client, sub

    def __iter__(self):
        return self

    def __next__(self) -> dict:
        try:
            return self._client._run(self._sub.__anext__())
        except StopAsyncIteration:
            raise StopIteration from None

    def next(self, timeout_s: float | None = None) -> dict:
        return self._client._run(self._sub.next(timeout_s))

    def pending(self) -> list[dict]:
        return self._client._run(_call(self._sub.pending))

    def add(self, channels) -> dict:
        return self._client._run(self._sub.add(channels))

    def set_rate(self, rate_hz: float) -> dict:
        return self._client._run(self._sub.set_rate(rate_hz))

    def close(self):
        return self._client._run(self._sub.close())

    @property
    def channels(self):
        return self._sub.channels

    @property
    def rate_hz(self):
        return self._sub.rate_hz

    @property
    def dropped(self) -> int:
        return self._sub.dropped


async def _call(fn, *args, **kwargs):
    return fn(*args, **kwargs)


class Client:
    """The synchronous client: an ``AsyncClient`` on a private event-loop thread; every method
    of it, blocking (same names, same arguments, same exceptions). A context manager:

        with Client(url, role="instructor", token=TOKEN) as c: ...
    """

    def __init__(self, url: str, role: str | None = None, token: str | None = None, **kwargs):
        self._async = AsyncClient(url, role, token, **kwargs)  # checks the URL and role before any thread
        self._loop = asyncio.new_event_loop()
        self._thread = threading.Thread(target=self._loop.run_forever, name="trfcs-client", daemon=True)
        self._thread.start()

    def _run(self, coro):
        fut = asyncio.run_coroutine_threadsafe(coro, self._loop)
        try:
            return fut.result()
        except KeyboardInterrupt:
            fut.cancel()
            raise

    def connect(self) -> "Client":
        """Connect (and wait for the hello); a refused connection closes this client's thread."""
        try:
            self._run(self._async.connect())
        except BaseException:
            self.close()
            raise
        return self

    def close(self):
        if self._loop.is_closed():
            return
        try:
            self._run(self._async.close())
        finally:
            self._loop.call_soon_threadsafe(self._loop.stop)
            self._thread.join(5)
            self._loop.close()

    def __enter__(self):
        return self.connect()

    def __exit__(self, *exc):
        self.close()

    def subscribe(self, channels=None, rate_hz: float | None = None) -> SyncSubscription:
        return SyncSubscription(self, self._run(self._async.subscribe(channels, rate_hz)))

    subscribe.__doc__ = AsyncClient.subscribe.__doc__

    def __getattr__(self, name):  # the read-only state: hello, last_frame, last_status, role ...
        if name.startswith("_") or name not in _STATE:
            raise AttributeError(name)
        return getattr(self._async, name)


_STATE = ("hello", "last_status", "last_frame", "footprint", "events", "role", "note", "bytes_received",
          "messages_received", "telemetry_received", "telemetry_bytes", "closed", "http_base", "ws_url", "token")


def _blocking(name):
    method = getattr(AsyncClient, name)

    @functools.wraps(method)
    def call(self, *args, **kwargs):
        return self._run(_call_or_await(getattr(self._async, name), *args, **kwargs))

    return call


async def _call_or_await(fn, *args, **kwargs):
    r = fn(*args, **kwargs)
    return await r if asyncio.iscoroutine(r) else r


for _name in ("press", "tic", "slider", "control", "failure", "time_scale", "takeover", "scenario", "recordings",
              "rewind", "takeover_replay", "ping", "debug", "request", "exchange", "send", "wait_until", "wait_dump", "printouts", "dumps",
              "status", "history"):
    setattr(Client, _name, _blocking(_name))
del _name

__all__ = ["AsyncClient", "Client", "ClientError", "CommandRefused", "ConnectionFailed", "Subscription",
           "SyncSubscription", "WaitTimeout", "endpoints", "frame_of", "history_array"]
