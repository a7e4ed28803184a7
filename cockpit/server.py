"""The cockpit server: FastAPI on uvicorn, the simulation core started and stopped in the app's
lifespan, the pages from web/, and the websocket /ws (protocol: cockpit/protocol.py,
docs/protocol.md).

Threads: uvicorn's event loop (this module: pages, websockets, fan-out), the core thread
(cockpit.pacing.Pacer: the only one that touches the simulation), and the 3D view's own threads
(cockpit.scene3d). Frames pass from the core to the loop through a latest-wins slot; each
client has one sender task with a one-slot telemetry mailbox (a slow client gets the newest
frame, never a backlog) and an ordered queue for everything else (replies, print-out, status).

Safety: binds 127.0.0.1 by default; HTTP and websocket requests must carry a Host header naming
this server (DNS rebinding) and a websocket ``Origin``, when present, must be the page's own
server or an ``--allowed-origin`` (absent is allowed: non-browser clients): cockpit/origins.py;
the instructor role needs the token (constant-time compare; never logged); files are served
only from web/ and, to the instructor, from the run folders. What one client can cost is bounded
(cockpit/limits.py): a message rate per connection, the pilot's inputs coalesced to the newest
value per input per frame, status answered from the last one published, and the core's command
queue bounded (cockpit/pacing.py).
"""

from __future__ import annotations

import asyncio
import contextlib
import dataclasses
import functools
import hmac
import logging
import os
import re
import secrets
import sys
import time
from collections import deque
from pathlib import Path

from fastapi import FastAPI, HTTPException, Request, WebSocket, WebSocketDisconnect
from fastapi.responses import FileResponse, HTMLResponse, JSONResponse, Response
from fastapi.staticfiles import StaticFiles

from cockpit import history
from cockpit import protocol as P
from cockpit.limits import DEFAULT_BURST, DEFAULT_RATE_PER_S, InputCoalescer, RateLimit
from cockpit.origins import Origins, station_urls
from cockpit.pacing import CoreBusy
from cockpit.subscriptions import fan_out_telemetry, subscribe
from cockpit.session import RUN_FILES, Core, list_runs, resolve_run, scenario_names
from sim_core import __version__
from sim_core.dos.mode_control import BUTTONS, ModeError
from sim_core.executive import FAILURES
from sim_core.resources import WEB_DIR
from sim_core.scenario import ScenarioError

log = logging.getLogger("cockpit")
MAX_CONTROL_QUEUE = 2048  # replies/print-out waiting for one client; beyond it the client is dropped
LOOPBACK = ("127.0.0.1", "localhost", "::1")

# who may send what (slider/control: the pilot, or the instructor after a takeover)
PERMISSIONS = {
    "button": ("instructor",), "tic": ("instructor",), "failure": ("instructor",), "time_scale": ("instructor",),
    "takeover": ("instructor",), "scenario": ("instructor",), "recordings": ("instructor",),
    "replay": ("instructor",), "rewind": ("instructor",), "takeover_replay": ("instructor",), "debug": ("instructor",), "slider": ("pilot", "instructor"),
    "control": ("pilot", "instructor"), "view3d": ("pilot", "instructor"), "ping": P.ROLES, "subscribe": P.ROLES,
}


@dataclasses.dataclass
class ServerConfig:
    host: str = "127.0.0.1"
    port: int = 8000
    viser_port: int | None = 8080  # None: no 3D view
    token: str | None = None  # the instructor's; generated when None
    scenario: str = "nominal"
    runs_dir: Path | None = Path("runs")  # None: no recording (tests only)
    slice_ms: float = 12.5
    status_interval_s: float = 1.0
    test_hooks: bool = False
    web_dir: Path = WEB_DIR
    allowed_origins: tuple = ()  # --allowed-origin: page origins (a reverse proxy) besides the server's own
    rate_limit_per_s: float = DEFAULT_RATE_PER_S  # messages a second per connection (<= 0: no limit)
    # the predictor display's feed (cockpit/predictor.py); TRFCS_PREDICTOR=0 turns it off
    predictor: bool = dataclasses.field(default_factory=lambda: _env_on("TRFCS_PREDICTOR"))
    predictor_interval_s: float = 0.45  # cockpit.predictor.DEFAULT_INTERVAL_S

    def __post_init__(self):
        if self.token is None:
            self.token = secrets.token_urlsafe(18)
        self.allowed_origins = tuple(self.allowed_origins)
        self.origins  # noqa: B018 - a bad --allowed-origin is refused now, not at the first request

    @property
    def loopback(self) -> bool:
        return self.host in LOOPBACK

    def url_host(self, request_host: str | None = None) -> str:
        if self.host in ("0.0.0.0", "::", ""):
            return request_host or "127.0.0.1"
        return f"[{self.host}]" if ":" in self.host else self.host

    @property
    def pilot_url(self) -> str:
        return f"http://{self.url_host()}:{self.port}/"

    @property
    def instructor_url(self) -> str:
        return f"http://{self.url_host()}:{self.port}/instructor?token={self.token}"

    @functools.cached_property
    def origins(self) -> Origins:
        return Origins(self.host, self.port, self.allowed_origins)

    def network_urls(self) -> list[tuple[str, str]]:
        """(pilot, instructor) URLs for a second computer: every address of the machine when
        bound to a wildcard (cockpit/origins.py); none on loopback."""
        return station_urls(self.host, self.port, self.token)


TOKEN_ENV = "TRFCS_TOKEN"


def resolve_token(token: str | None = None, token_file: str | None = None, environ=os.environ) -> str | None:
    """The instructor token from ``--token``, ``--token-file PATH`` (its first line, stripped;
    not on the command line, so not in the process list) or the environment variable
    ``TRFCS_TOKEN``, in that order; None (generate one) when none is given. ValueError for
    both flags at once, an unreadable or empty file, or an empty token."""
    if token is not None and token_file is not None:
        raise ValueError("--token and --token-file: give one of them")
    if token_file is not None:
        try:
            with open(token_file, encoding="utf-8") as f:
                token = f.readline().strip()
        except (OSError, UnicodeDecodeError) as exc:
            raise ValueError(f"--token-file {token_file!r}: {exc.__class__.__name__}: {getattr(exc, 'strerror', None) or exc}") from None
        if not token:
            raise ValueError(f"--token-file {token_file!r}: the file's first line is empty")
    elif token is None and environ.get(TOKEN_ENV) is not None:
        token = environ[TOKEN_ENV].strip()
        if not token:
            raise ValueError(f"{TOKEN_ENV} is set but empty")
    if token is not None and not token:
        raise ValueError("--token: empty")
    return token


def _env_on(name: str, default: str = "1") -> bool:
    return os.environ.get(name, default).strip().lower() not in ("0", "off", "no", "false")


class HostCheck:
    """ASGI middleware: refuse a request whose Host header is not this server (DNS rebinding;
    the rule: cockpit.origins.Origins.host_allowed), HTTP with 400, a websocket before its
    handshake (403)."""

    def __init__(self, app, config: ServerConfig):
        self.app, self.config = app, config

    async def __call__(self, scope, receive, send):
        if scope["type"] in ("http", "websocket"):
            host = ""
            for k, v in scope.get("headers", ()):
                if k == b"host":
                    host = v.decode("latin-1")
                    break
            if not self.config.origins.host_allowed(host):
                if scope["type"] == "http":
                    await send({"type": "http.response.start", "status": 400,
                                "headers": [(b"content-type", b"text/plain")]})
                    await send({"type": "http.response.body", "body": b"invalid Host header"})
                else:
                    await send({"type": "websocket.close", "code": 1008})
                return
        await self.app(scope, receive, send)


class Client:
    def __init__(self, ws: WebSocket, role: str, cid: int, requested: str,
                 rate_per_s: float = DEFAULT_RATE_PER_S):
        self.ws, self.role, self.id, self.requested = ws, role, cid, requested
        self.limit = RateLimit(rate_per_s, max(DEFAULT_BURST, 2 * rate_per_s))
        self.telemetry: str | None = None
        self.footprint: str | None = None  # the newest predictor footprint (latest-wins, like telemetry)
        self.control: deque = deque()
        self.wake = asyncio.Event()
        self.sent = 0
        self.replaced = 0  # telemetry frames overwritten before this client took them
        self.subscription = None  # cockpit.subscriptions.Subscription; None: the default stream
        self.closed = False
        self.closing: str | None = None  # close (1008, this reason) once the queued replies are sent

    def put_telemetry(self, text: str):
        if self.telemetry is not None:
            self.replaced += 1
        self.telemetry = text
        self.wake.set()

    def put_footprint(self, text: str):
        self.footprint = text
        self.wake.set()

    def put(self, msg: dict | str):
        if self.closed:
            return
        if len(self.control) >= MAX_CONTROL_QUEUE:
            self.closed = True  # a client that floods without reading: dropped, never a backlog
            self.wake.set()
            return
        self.control.append(msg if isinstance(msg, str) else P.dumps(msg))
        self.wake.set()

    async def sender(self):
        ws = self.ws
        try:
            while not self.closed:
                await self.wake.wait()
                self.wake.clear()
                while self.control and not self.closed:
                    await ws.send_text(self.control.popleft())
                    self.sent += 1
                if self.closing is not None:
                    with contextlib.suppress(Exception):
                        await ws.close(code=1008, reason=self.closing)
                    return
                if self.footprint is not None and not self.closed:
                    text, self.footprint = self.footprint, None
                    await ws.send_text(text)
                    self.sent += 1
                if self.telemetry is not None and not self.closed:
                    text, self.telemetry = self.telemetry, None
                    await ws.send_text(text)
                    self.sent += 1
            if self.closed:
                with contextlib.suppress(Exception):
                    await ws.close(code=1008, reason="too many unread messages")
        except (WebSocketDisconnect, RuntimeError, ConnectionError, asyncio.CancelledError):
            pass
        except Exception:  # a client's fault never reaches the simulation
            log.debug("sender for client %s ended", self.id, exc_info=True)


class Hub:
    """The clients, the fan-out of frames and events, and the roles' state (pilot, takeover)."""

    def __init__(self, core: Core, loop: asyncio.AbstractEventLoop, config: ServerConfig):
        self.core, self.loop, self.config = core, loop, config
        self.clients: dict[int, Client] = {}
        self._next_id = 1
        self.pilot: Client | None = None
        self.takeover = False
        self._frame_pending = False
        self._last_seq = -1
        self.last_status: dict = {}
        self.last_status_text = P.dumps({"type": "status", "error": "starting"})  # what GET /api/status answers
        # the pilot's inputs: the newest value per input, to the core at most once per frame
        self.inputs = InputCoalescer(self._apply_inputs, self._reply_input, self._frame_period_s)
        self.scene3d = None
        self.frames_out = 0
        self._status_soon = False
        self.predictor = None  # cockpit.predictor.PredictorFeed, when on
        self.footprint_text: str | None = None  # the newest footprint, for clients that connect later
        self.footprints_out = 0

    # -- from the core thread ----------------------------------------------------------------
    def notify_frame(self):  # core thread
        if not self._frame_pending:
            self._frame_pending = True
            self.loop.call_soon_threadsafe(self._fan_out)

    def core_event(self, kind, payload):  # core thread
        self.loop.call_soon_threadsafe(self._on_event, kind, payload)

    def publish_footprint(self, msg: dict):  # the predictor feed's thread
        if self.scene3d is not None:
            self.scene3d.set_footprint(msg)  # drawn by the 3D view's own thread
        text = P.dumps(msg)
        try:
            self.loop.call_soon_threadsafe(self._fan_footprint, text)
        except RuntimeError:  # the loop has closed (shutting down)
            pass

    # -- in the loop ------------------------------------------------------------------------
    def _fan_out(self):
        self._frame_pending = False
        frame = self.core.slot.get()
        if frame is None or frame.get("seq") == self._last_seq:
            return
        self._last_seq = frame.get("seq")
        self.frames_out += 1
        fan_out_telemetry(frame, list(self.clients.values()))

    def _fan_footprint(self, text: str):
        self.footprint_text = text
        self.footprints_out += 1
        for c in list(self.clients.values()):
            c.put_footprint(text)

    def broadcast(self, msg: dict, roles=P.ROLES):
        text = P.dumps(msg)
        for c in list(self.clients.values()):
            if c.role in roles:
                c.put(text)

    def _on_event(self, kind, payload):
        if kind == "printout":
            lines = payload["lines"]
            self.broadcast({"type": "printout", "lines": lines, "text": "\n".join(lines) + "\n",
                            "source": payload.get("source")})
        elif kind == "fault":
            self.broadcast({"type": "fault", **payload}, roles=("instructor",))
            self.status_soon()
        elif kind == "replay":
            self.broadcast({"type": "replay", **payload}, roles=("instructor",))
            self.status_soon()
        elif kind == "session":
            asyncio.ensure_future(self.send_hellos())
        elif kind == "changed":
            self.status_soon()
        elif kind == "rewinding":  # the core is busy re-flying: the last status, with the progress
            st = {**self.last_status, "type": "status", "rewinding": payload}
            self.last_status = st
            self.last_status_text = P.dumps(st)
            self.broadcast(st)
            if payload is None:
                self.status_soon()

    def status_soon(self):
        if not self._status_soon:
            self._status_soon = True
            self.loop.call_later(0.05, lambda: asyncio.ensure_future(self.send_status()))

    async def core_call(self, fn, timeout=5.0):
        return await asyncio.wait_for(asyncio.wrap_future(self.core.call(fn)), timeout)

    async def status(self) -> dict:
        st = await self.core_call(self.core.cmd_status)
        st["type"] = "status"
        st["time_scale_pace"] = self.core.driver.time_scale
        st["clients"] = [{"id": c.id, "role": c.role} for c in self.clients.values()]
        st["takeover"] = self.takeover
        st["pilot_connected"] = self.pilot is not None
        st["scene3d"] = self.scene3d.status() if self.scene3d is not None else {"running": False, "note": "off"}
        st["frames_out"] = self.frames_out
        st["predictor"] = self.predictor.status() if self.predictor is not None else {"enabled": False, "state": "off"}
        if self.core.errors:
            st["core_errors"] = len(self.core.errors)
        return st

    async def send_status(self):
        self._status_soon = False
        try:
            st = await self.status()
        except Exception as exc:
            st = {"type": "status", "error": f"core not answering: {exc!r}"}
        self.last_status = st
        self.last_status_text = P.dumps(st)
        self.broadcast(st)

    async def status_loop(self):
        while True:
            await asyncio.sleep(self.config.status_interval_s)
            await self.send_status()

    async def hello(self, client: Client, note: str | None = None, request_host: str | None = None) -> dict:
        info = await self.core_call(self.core.session_info)
        st = await self.core_call(self.core.cmd_status)
        viser = self.scene3d.url(request_host) if self.scene3d is not None else None
        return {
            "type": "hello", "protocol": P.PROTOCOL_VERSION, "server": {"version": __version__},
            "role": client.role, "requested_role": client.requested, "client_id": client.id, "note": note,
            "session": info, "scenarios": scenario_names(), "variables": P.variable_table(),
            "channels": list(P.C.CHANNEL_NAMES), "meters": P.METERS,
            "sliders": {k: {kk: vv for kk, vv in v.items() if kk != "input"} for k, v in P.SLIDERS.items()},
            "buttons": list(BUTTONS), "failures": list(FAILURES), "control_modes": list(P.CONTROL_MODES),
            "time_scales": list(P.TIME_SCALES), "control": st.get("control"), "takeover": self.takeover,
            "viser_url": viser, "scene3d": self.scene3d.status() if self.scene3d is not None else None,
            "limits": {"max_message_bytes": P.MAX_MESSAGE_BYTES, "slice_ms": self.config.slice_ms},
            "permissions": {k: list(v) for k, v in PERMISSIONS.items() if k != "debug" or self.config.test_hooks},
            "status": st,
        }

    async def send_hellos(self):
        for c in list(self.clients.values()):
            with contextlib.suppress(Exception):
                c.put(await self.hello(c))
        await self.send_status()

    def add(self, ws, role, requested) -> Client:
        c = Client(ws, role, self._next_id, requested, self.config.rate_limit_per_s)
        self._next_id += 1
        self.clients[c.id] = c
        if role == "pilot":
            self.pilot = c
        return c

    def remove(self, c: Client):
        self.clients.pop(c.id, None)
        c.closed = True
        c.wake.set()
        if self.pilot is c:
            self.pilot = None

    # -- commands ---------------------------------------------------------------------------
    async def handle(self, c: Client, data):
        try:
            msg = P.parse_client_message(data)
        except P.ProtocolError as exc:
            return c.put(_error(exc.reason, exc.fields, id=exc.id))
        kind = msg.type
        mid = msg.id
        if c.role not in PERMISSIONS[kind]:
            if c.role == "observer":
                return c.put(_error(f"{kind}: observers watch; they send no commands", id=mid))
            who = " or ".join(PERMISSIONS[kind])
            return c.put(_error(f"{kind}: refused for the {c.role} (the {who}'s)", id=mid))
        if kind in ("slider", "control"):
            if c.role == "pilot" and self.takeover:
                return c.put(_error(f"{kind}: the instructor has taken over the controls", id=mid))
            if c.role == "instructor" and not self.takeover:
                return c.put(_error(f"{kind}: the pilot's control: take over first (takeover)", id=mid))
        if kind == "debug" and not self.config.test_hooks:
            return c.put(_error("debug: test hooks are off (serve --test-hooks)", id=mid))
        if kind in ("slider", "control"):  # answered when the coalesced value reaches the core
            return self.inputs.put(kind, msg.name if kind == "slider" else "mode",
                                   msg.value if kind == "slider" else msg.mode, c, mid)
        core = self.core
        try:
            if kind == "ping":
                return c.put({"type": "pong", "id": mid})
            if kind == "subscribe":
                return c.put({"type": "ack", "of": kind, "id": mid, "result": subscribe(c, msg),
                              "seq": self.core.pacer.seq})
            if kind == "takeover":
                self.takeover = msg.active
                self.broadcast({"type": "takeover", "active": self.takeover})
                result = {"active": self.takeover}
                self.status_soon()
            elif kind == "recordings":
                runs = list_runs(self.config.runs_dir) if self.config.runs_dir is not None else []
                from sim_core.branching import branch_tree

                return c.put({"type": "recordings", "runs": runs, "tree": branch_tree(runs), "id": mid})
            elif kind == "button":
                result = await self.core_call(lambda: core.cmd_button(msg.name))
            elif kind == "tic":
                result = await self.core_call(lambda: core.cmd_tic(dict(msg.values)))
            elif kind == "failure":
                result = await self.core_call(lambda: core.cmd_failure(msg.name, msg.jet, msg.clear))
            elif kind == "time_scale":
                result = await self.core_call(lambda: core.cmd_time_scale(msg.value))
            elif kind == "scenario":
                result = await self.core_call(lambda: core.cmd_scenario(msg.name), timeout=30)
            elif kind == "replay":
                if msg.stop:
                    result = await self.core_call(core.cmd_replay_stop)
                elif msg.pause is not None:
                    result = await self.core_call(lambda: core.cmd_replay_pause(msg.pause))
                elif msg.seek_s is not None:
                    result = await self.core_call(lambda: core.cmd_replay_seek(msg.seek_s), timeout=60)
                else:
                    result = await self.core_call(lambda: core.cmd_replay(msg.run, msg.time_scale), timeout=30)
            elif kind == "rewind":
                result = await self.core_call(lambda: core.cmd_rewind(msg.t_s), timeout=60)
            elif kind == "takeover_replay":
                result = await self.core_call(core.cmd_takeover_replay, timeout=60)
            elif kind == "view3d":  # the 3D view's thread applies it; the core is not involved
                if self.scene3d is None or self.scene3d.server is None:
                    raise ValueError("the 3D view is not running on this server")
                if msg.view is not None:
                    self.scene3d.set_view(msg.view)
                if msg.track_channel is not None:
                    self.scene3d.set_track_channel(msg.track_channel)
                result = {"view": self.scene3d.view, "track_channel": self.scene3d.track_channel}
            elif kind == "debug" and msg.action.startswith("predictor_"):
                result = await self._predictor_debug(msg.action)
            elif kind == "debug":
                result = await self.core_call(lambda: core.cmd_debug(msg.action))
            else:  # pragma: no cover - the parser knows every type
                return c.put(_error(f"{kind}: not handled", id=mid))
        except Exception as exc:  # never let one message take the server down
            return c.put(_refusal(kind, exc, mid))
        c.put({"type": "ack", "of": kind, "id": mid, "result": result, "seq": self.core.pacer.seq})
        if kind in ("button", "tic", "time_scale", "control", "failure", "scenario", "replay", "view3d", "rewind",
                    "takeover_replay"):
            self.status_soon()

    # -- the pilot's inputs, coalesced (cockpit/limits.py) ---------------------------------------
    def _frame_period_s(self) -> float:
        st = self.last_status
        try:
            return float(st["dlt_s"]) / float(st["time_scale"])
        except (KeyError, TypeError, ValueError, ZeroDivisionError):
            return 0.05

    async def _apply_inputs(self, items):
        core = self.core
        return await self.core_call(lambda: core.cmd_inputs(items))

    def _reply_input(self, c: Client, mid, kind: str, ok: bool, result):
        if not ok:
            c.put(_refusal(kind, result, mid))
            return
        c.put({"type": "ack", "of": kind, "id": mid, "result": result})
        if kind == "control":
            self.status_soon()

    def check_rate(self, c: Client) -> bool:
        """A message of c within its rate limit? Past it, the message is dropped and c is told
        at most once a second how many were; a flood (cockpit.limits.FLOOD_FACTOR) closes c."""
        if c.limit.allow():
            return True
        n = c.limit.report_due()
        if n:
            flood = c.limit.flood
            c.put(_error(f"rate limit: more than {c.limit.rate:g} messages a second from this connection; "
                         f"{n} dropped (unparsed, unanswered) since the last report"
                         + ("; a flood: closing the connection" if flood else ""), None))
            if flood:
                c.closing = "rate limit: flood"
                c.wake.set()
        return False


    async def _predictor_debug(self, action: str) -> dict:
        from cockpit.predictor import capture_state, state_for_json

        if action == "predictor_state":  # the state the predictor would fly from now
            snap = await self.core_call(lambda: capture_state(self.core.driver))
            return {"state": state_for_json(snap)}
        if self.predictor is None:
            raise ValueError("the predictor is off (ServerConfig.predictor / TRFCS_PREDICTOR)")
        if action in ("predictor_on", "predictor_off"):
            self.predictor.set_enabled(action == "predictor_on")
            return self.predictor.status()
        raise ValueError(f"debug {action!r}")


def _refusal(kind: str, exc: BaseException, mid) -> dict:
    """The error that answers a command the core (or the server) refused with exc."""
    if isinstance(exc, ModeError):
        return _error(f"{kind}: {'; '.join(exc.messages)}", id=mid)
    if isinstance(exc, ScenarioError):
        return _error(f"{kind} refused: {'; '.join(str(exc).splitlines())}", _fields_of(str(exc)), id=mid)
    if isinstance(exc, (ValueError, KeyError)):
        return _error(f"{kind}: {exc}", id=mid)
    if isinstance(exc, asyncio.TimeoutError):
        return _error(f"{kind}: the core did not answer in time", id=mid)
    if isinstance(exc, CoreBusy):
        return _error(f"{kind}: {exc}", id=mid)
    log.error("command %s failed", kind, exc_info=exc)
    return _error(f"{kind}: failed: {exc!r}", id=mid)


def _error(reason: str, fields: dict | None = None, id=None) -> dict:
    msg = {"type": "error", "reason": reason}
    if fields:
        msg["fields"] = fields
    if id is not None:
        msg["id"] = id
    return msg


def _fields_of(text: str) -> dict:
    """'tic.altitude_ft: must be ...' lines -> {altitude_ft: 'must be ...'}."""
    out = {}
    for line in text.splitlines():
        head, _, rest = line.partition(": ")
        key = head.split(".", 1)[1] if "." in head else "values"
        out.setdefault(key, rest or line)
    return out


_FALLBACK = """<!doctype html><meta charset="utf-8"><title>TRFCS {what}</title>
<body style="font-family:monospace;background:#111;color:#ddd"><h1>TRFCS re-entry simulator: {what}</h1>
<p>The browser pages (web/{page}) are not installed; this is the server's placeholder. Telemetry:
<pre id="t">connecting...</pre>
<script>
const q = new URLSearchParams(location.search);
const role = "{role}";
const ws = new WebSocket(`ws://${{location.host}}/ws?role=${{role}}` + (q.get("token") ? `&token=${{q.get("token")}}` : ""));
ws.onmessage = (e) => {{ const m = JSON.parse(e.data);
  if (m.type === "telemetry") document.getElementById("t").textContent =
    `t = ${{m.t_s.toFixed(2)}} s  mode ${{m.mode}}  h = ${{Math.round(m.h_ft)}} ft  v = ${{Math.round(m.v_fps)}} ft/s`; }};
</script></body>"""


def create_app(config: ServerConfig | None = None) -> FastAPI:
    config = config or ServerConfig()
    state: dict = {}

    @contextlib.asynccontextmanager
    async def lifespan(app: FastAPI):
        loop = asyncio.get_running_loop()
        sys.setswitchinterval(0.001)  # the core thread waits at most ~1 ms for the GIL
        core = await asyncio.to_thread(Core, config.scenario, config.runs_dir, config.slice_ms)
        hub = Hub(core, loop, config)
        core._on_event = hub.core_event
        core.slot.subscribe(hub.notify_frame)
        if config.viser_port is not None:
            from cockpit.scene3d import Scene3D

            hub.scene3d = Scene3D(core.slot, port=config.viser_port, host=config.host)
            await asyncio.to_thread(hub.scene3d.start)
            sc = core.live.scenario
            hub.scene3d.set_target(sc.target_lat_deg, sc.target_lon_deg)
            if hub.scene3d.error:
                log.warning("3D view: %s", hub.scene3d.error)
        core.start()
        if config.predictor:
            from cockpit.predictor import PredictorFeed, capture_state

            hub.predictor = PredictorFeed(lambda: core.call(lambda: capture_state(core.driver)), hub.publish_footprint,
                                          interval_s=config.predictor_interval_s)
            hub.predictor.start()
        state.update(core=core, hub=hub)
        app.state.core, app.state.hub, app.state.config = core, hub, config
        hub.inputs.start()
        await hub.send_status()  # GET /api/status has a status to answer before the first second
        task = asyncio.create_task(hub.status_loop())
        try:
            yield
        finally:
            task.cancel()
            await hub.inputs.stop()
            for c in list(hub.clients.values()):
                hub.remove(c)
            if hub.predictor is not None:
                await asyncio.to_thread(hub.predictor.stop)
            if hub.scene3d is not None:
                await asyncio.to_thread(hub.scene3d.stop)
            await asyncio.to_thread(core.stop)

    app = FastAPI(title="TRFCS cockpit", lifespan=lifespan, docs_url=None, redoc_url=None, openapi_url=None)
    web = Path(config.web_dir)

    def page(name: str, what: str, role: str):
        path = web / name
        if path.is_file():
            return FileResponse(path, headers={"Cache-Control": "no-cache"})
        return HTMLResponse(_FALLBACK.format(what=what, page=name, role=role))

    @app.get("/")
    async def pilot_page():
        return page("index.html", "pilot cockpit", "pilot")

    @app.get("/instructor")
    async def instructor_page():
        return page("instructor.html", "instructor station", "instructor")

    @app.get("/debrief")
    async def debrief_page():
        return page("debrief.html", "debrief", "instructor")

    @app.get("/api/debrief")
    async def api_debrief(run: str, token: str | None = None):
        """The branches of the flight ``run`` belongs to, compared (sim_core/studies/debrief.py)."""
        _check_token(token)
        if config.runs_dir is None:
            raise HTTPException(status_code=404)
        try:
            folder = resolve_run(config.runs_dir, run)
        except ValueError as exc:
            return JSONResponse(_error(f"debrief: {exc}"), status_code=404)
        from sim_core.studies.debrief import compare_branches

        return JSONResponse(P._clean(await asyncio.to_thread(compare_branches, folder)))

    @app.get("/api/status")
    async def api_status():
        # the last status published (1 Hz and soon after a change): a poller never reaches the core
        return Response(state["hub"].last_status_text, media_type="application/json")

    @app.get("/api/history")
    async def api_history(request: Request):
        """The live recording so far by channel and time span (cockpit/history.py); no token: it
        is what every observer's telemetry shows."""
        hub: Hub = state["hub"]
        params = request.query_params
        repeated = sorted({k for k in params.keys() if len(params.getlist(k)) > 1})
        try:
            if repeated:
                raise P.ProtocolError(f"history: {', '.join(repeated)} given more than once",
                                      {k: "given more than once" for k in repeated})
            q = P.parse_history_query(dict(params))
            sel = await hub.core_call(lambda: history.select(hub.core.live.ex, q))
        except P.ProtocolError as exc:
            return JSONResponse(_error(exc.reason, exc.fields), status_code=400)
        except history.HistoryError as exc:
            return JSONResponse(_error(exc.reason, exc.fields), status_code=exc.status)
        except asyncio.TimeoutError:
            return JSONResponse(_error("history: the core did not answer in time"), status_code=503)
        live = hub.core.live
        extra = {"source": "live", "scenario": live.scenario.name,
                 "run": live.run_dir.name if live.run_dir is not None else None}
        text = await asyncio.to_thread(history.body, sel, q, extra)
        return Response(text, media_type="application/json")

    def _check_token(token: str | None):
        if not token or not hmac.compare_digest(token.encode(), config.token.encode()):
            raise HTTPException(status_code=403, detail="instructor token required")

    @app.get("/api/runs")
    async def api_runs(token: str | None = None):
        _check_token(token)
        return list_runs(config.runs_dir) if config.runs_dir is not None else []

    @app.get("/api/runs/{run}/{name}")
    async def api_run_file(run: str, name: str, token: str | None = None):
        _check_token(token)
        if config.runs_dir is None or name not in RUN_FILES:
            raise HTTPException(status_code=404)
        try:
            folder = resolve_run(config.runs_dir, run)
        except ValueError:
            raise HTTPException(status_code=404) from None
        path = folder / name
        if not path.is_file():
            raise HTTPException(status_code=404)
        return FileResponse(path)

    @app.websocket("/ws")
    async def ws_endpoint(ws: WebSocket):
        if not config.origins.origin_allowed(ws.headers.get("origin"), ws.headers.get("host")):
            await ws.close(code=1008)  # before accept: the handshake is refused (HTTP 403)
            return
        role = ws.query_params.get("role", "observer")
        token = ws.query_params.get("token")
        await ws.accept()
        hub: Hub = state["hub"]
        if role not in P.ROLES:
            await ws.send_text(P.dumps(_error(f"role {role[:40]!r}: one of {', '.join(P.ROLES)}")))
            await ws.close(code=4400)
            return
        if role == "instructor" and (not token or not hmac.compare_digest(token.encode(), config.token.encode())):
            await ws.send_text(P.dumps(_error("instructor: a valid token is required")))
            await ws.close(code=4401)
            return
        note, requested = None, role
        if role == "pilot" and hub.pilot is not None:
            role, note = "observer", "a pilot is already connected: you joined as an observer"
        c = hub.add(ws, role, requested)
        sender = asyncio.create_task(c.sender())
        try:
            host = (ws.headers.get("host") or "").rsplit(":", 1)[0] or None
            c.put(await hub.hello(c, note, host))
            if hub.footprint_text is not None:
                c.put_footprint(hub.footprint_text)
            while not c.closed and c.closing is None:
                msg = await ws.receive()
                if msg["type"] == "websocket.disconnect":
                    break
                if not hub.check_rate(c):
                    # a turn for everyone else: while a flooder's frames are buffered, neither
                    # this loop nor the websocket reader would otherwise ever wait, and no other
                    # connection (nor an HTTP request) would be served until it stopped
                    await asyncio.sleep(0)
                    continue
                data = msg.get("text")
                if data is None:
                    data = msg.get("bytes") or b""
                await hub.handle(c, data)
            if c.closing is not None:  # the sender sends the error reply, then closes (1008)
                with contextlib.suppress(Exception):
                    await asyncio.wait_for(sender, 2.0)
        except (WebSocketDisconnect, RuntimeError, ConnectionError):
            pass
        except Exception:
            log.exception("client %s", c.id)
        finally:
            hub.remove(c)
            sender.cancel()
            with contextlib.suppress(BaseException):
                await sender

    if web.is_dir():
        app.mount("/static", StaticFiles(directory=web), name="static")
    return HostCheck(app, config)


class _TokenRedactor(logging.Filter):
    """Replaces the instructor token (and any ``token=`` query value) in a log record."""

    def __init__(self, token: str):
        super().__init__()
        self.token = token

    def filter(self, record: logging.LogRecord) -> bool:
        # message and arguments redacted one by one: uvicorn's access formatter unpacks the args
        if isinstance(record.msg, str):
            record.msg = self.redact(record.msg)
        if isinstance(record.args, tuple):
            record.args = tuple(self.redact(a) if isinstance(a, str) else a for a in record.args)
        elif isinstance(record.args, dict):
            record.args = {k: self.redact(v) if isinstance(v, str) else v for k, v in record.args.items()}
        return True

    def redact(self, text: str) -> str:
        text = _TOKEN_QUERY.sub(r"\1token=[redacted]", text)
        return text.replace(self.token, "[redacted]") if self.token else text


_TOKEN_QUERY = re.compile(r"([?&])token=[^&\s\"']*")
LOGGERS_REDACTED = ("uvicorn", "uvicorn.access", "uvicorn.error", "uvicorn.asgi", "websockets", "cockpit", "fastapi")


def redact_token_in_logs(token: str):
    """Install the redactor on the loggers a request line or an error could reach (after
    uvicorn has configured its logging: its Config does that)."""
    redactor = _TokenRedactor(token)
    for name in LOGGERS_REDACTED:
        lg = logging.getLogger(name)
        if not any(isinstance(f, _TokenRedactor) for f in lg.filters):
            lg.addFilter(redactor)
    # and on their handlers (and the root's), which also see the records of child loggers
    for name in (*LOGGERS_REDACTED, None):
        for handler in logging.getLogger(name).handlers:
            if not any(isinstance(f, _TokenRedactor) for f in handler.filters):
                handler.addFilter(redactor)


def make_uvicorn_config(app, config: ServerConfig, log_level="warning"):
    import uvicorn

    return uvicorn.Config(app, host=config.host, port=config.port, log_level=log_level, lifespan="on",
                          ws_max_size=P.HARD_MAX_FRAME_BYTES, ws_per_message_deflate=False,
                          ws_ping_interval=20.0, ws_ping_timeout=20.0,
                          # an idle keep-alive connection is closed after 30 s, not 5: a poller whose
                          # next request meets a busy loop must not find its connection closed under it
                          timeout_keep_alive=30)


def serve(config: ServerConfig, open_browser: bool = False, log_level: str = "warning"):
    """Run the server in this thread until interrupted (python run_sim.py serve)."""
    import threading
    import uvicorn
    import webbrowser

    app = create_app(config)
    server = uvicorn.Server(make_uvicorn_config(app, config, log_level))
    redact_token_in_logs(config.token)  # uvicorn's access log would show /ws?...&token=...
    # the one place the token is printed: the instructor's URLs, once, at start
    print(f"pilot cockpit:      {config.pilot_url}")
    print(f"instructor station: {config.instructor_url}")
    network = config.network_urls()
    if network:
        print("from another computer (every address of this machine):")
        for pilot, instructor in network:
            print(f"  pilot cockpit:      {pilot}")
            print(f"  instructor station: {instructor}")
    elif not config.loopback:
        print("from another computer: no network address found on this machine")
    if config.viser_port is not None:
        print(f"3D view:            http://{config.url_host()}:{config.viser_port}/ (if free; see the status)")
    print(f"scenario {config.scenario}; recording to {config.runs_dir}" if config.runs_dir else "recording off")
    # the lifespan builds the machine before uvicorn listens: on a first start numba compiles its
    # kernels (about half a minute; later starts load them from the cache in a second or two)
    print("starting (the first start compiles the simulation's kernels: 3 to 4 minutes on 2 cores; later starts load them) ...")
    sys.stdout.flush()

    def announce_ready():
        while not server.started and not server.should_exit:
            time.sleep(0.2)
        if server.started:
            print(f"ready: serving on {config.pilot_url}", flush=True)
            if open_browser:
                webbrowser.open(config.pilot_url)

    threading.Thread(target=announce_ready, name="announce-ready", daemon=True).start()
    try:
        server.run()
    except KeyboardInterrupt:  # uvicorn re-raises the SIGINT after its graceful shutdown
        pass
    return 0


__all__ = ["ServerConfig", "create_app", "make_uvicorn_config", "redact_token_in_logs", "resolve_token", "serve"]
