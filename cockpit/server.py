"""The cockpit server: FastAPI on uvicorn, the simulation core started and stopped in the app's
lifespan, the pages from web/, and the websocket /ws (protocol: cockpit/protocol.py,
docs/protocol.md).

Threads: uvicorn's event loop (this module: pages, websockets, fan-out), the core thread
(cockpit.pacing.Pacer: the only one that touches the simulation), and the 3D view's own threads
(cockpit.scene3d). Frames pass from the core to the loop through a latest-wins slot; each
client has one sender task with a one-slot telemetry mailbox (a slow client gets the newest
frame, never a backlog) and an ordered queue for everything else (replies, print-out, status).

Safety: binds 127.0.0.1 by default; HTTP and websocket requests must carry a Host header naming
this server (DNS rebinding) and a websocket ``Origin``, when present, must be this server's own
(absent is allowed: non-browser clients); the instructor role needs the token (constant-time
compare); files are served only from web/ and, to the instructor, from the run folders.
"""

from __future__ import annotations

import asyncio
import contextlib
import dataclasses
import hmac
import logging
import os
import secrets
import sys
import time
from collections import deque
from pathlib import Path

from fastapi import FastAPI, HTTPException, WebSocket, WebSocketDisconnect
from fastapi.responses import FileResponse, HTMLResponse, JSONResponse
from fastapi.staticfiles import StaticFiles

from cockpit import protocol as P
from cockpit.session import RUN_FILES, Core, list_runs, resolve_run, scenario_names
from sim_core import __version__
from sim_core.dos.mode_control import BUTTONS, ModeError
from sim_core.executive import FAILURES
from sim_core.scenario import ScenarioError

log = logging.getLogger("cockpit")
ROOT = Path(__file__).resolve().parents[1]
WEB_DIR = ROOT / "web"
MAX_CONTROL_QUEUE = 2048  # replies/print-out waiting for one client; beyond it the client is dropped
LOOPBACK = ("127.0.0.1", "localhost", "::1")

# who may send what (slider/control: the pilot, or the instructor after a takeover)
PERMISSIONS = {
    "button": ("instructor",), "tic": ("instructor",), "failure": ("instructor",), "time_scale": ("instructor",),
    "takeover": ("instructor",), "scenario": ("instructor",), "recordings": ("instructor",),
    "replay": ("instructor",), "debug": ("instructor",), "slider": ("pilot", "instructor"),
    "control": ("pilot", "instructor"), "view3d": ("pilot", "instructor"), "ping": P.ROLES,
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
    allowed_origins: tuple = ()
    # the predictor display's feed (cockpit/predictor.py); TRFCS_PREDICTOR=0 turns it off
    predictor: bool = dataclasses.field(default_factory=lambda: _env_on("TRFCS_PREDICTOR"))
    predictor_interval_s: float = 0.45  # cockpit.predictor.DEFAULT_INTERVAL_S

    def __post_init__(self):
        if self.token is None:
            self.token = secrets.token_urlsafe(18)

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

    def allowed_origin_set(self) -> set:
        hosts = set(LOOPBACK) | {"[::1]"} | {self.url_host()}
        out = {f"http://{h}:{self.port}" for h in hosts} | {f"https://{h}:{self.port}" for h in hosts}
        return out | set(self.allowed_origins)


def _env_on(name: str, default: str = "1") -> bool:
    return os.environ.get(name, default).strip().lower() not in ("0", "off", "no", "false")


class HostCheck:
    """ASGI middleware: refuse a request whose Host header is not this server (DNS rebinding),
    HTTP with 400, a websocket before its handshake (403)."""

    def __init__(self, app, config: ServerConfig):
        self.app, self.config = app, config

    async def __call__(self, scope, receive, send):
        if scope["type"] in ("http", "websocket") and self.config.loopback:
            host = ""
            for k, v in scope.get("headers", ()):
                if k == b"host":
                    host = v.decode("latin-1")
                    break
            name = host.rsplit(":", 1)[0] if not host.startswith("[") else host.split("]")[0] + "]"
            if name.strip("[]") not in LOOPBACK:
                if scope["type"] == "http":
                    await send({"type": "http.response.start", "status": 400,
                                "headers": [(b"content-type", b"text/plain")]})
                    await send({"type": "http.response.body", "body": b"invalid Host header"})
                else:
                    await send({"type": "websocket.close", "code": 1008})
                return
        await self.app(scope, receive, send)


class Client:
    def __init__(self, ws: WebSocket, role: str, cid: int, requested: str):
        self.ws, self.role, self.id, self.requested = ws, role, cid, requested
        self.telemetry: str | None = None
        self.footprint: str | None = None  # the newest predictor footprint (latest-wins, like telemetry)
        self.control: deque = deque()
        self.wake = asyncio.Event()
        self.sent = 0
        self.replaced = 0  # telemetry frames overwritten before this client took them
        self.closed = False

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
        text = P.telemetry_text(frame)
        self.frames_out += 1
        for c in list(self.clients.values()):
            c.put_telemetry(text)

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
        c = Client(ws, role, self._next_id, requested)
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
        core = self.core
        try:
            if kind == "ping":
                return c.put({"type": "pong", "id": mid})
            if kind == "takeover":
                self.takeover = msg.active
                self.broadcast({"type": "takeover", "active": self.takeover})
                result = {"active": self.takeover}
                self.status_soon()
            elif kind == "recordings":
                runs = list_runs(self.config.runs_dir) if self.config.runs_dir is not None else []
                return c.put({"type": "recordings", "runs": runs, "id": mid})
            elif kind == "button":
                result = await self.core_call(lambda: core.cmd_button(msg.name))
            elif kind == "tic":
                result = await self.core_call(lambda: core.cmd_tic(dict(msg.values)))
            elif kind == "slider":
                result = await self.core_call(lambda: core.cmd_slider(msg.name, msg.value))
            elif kind == "control":
                result = await self.core_call(lambda: core.cmd_control(msg.mode))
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
        except ModeError as exc:
            return c.put(_error(f"{kind}: {'; '.join(exc.messages)}", id=mid))
        except ScenarioError as exc:
            fields = _fields_of(str(exc))
            return c.put(_error(f"{kind} refused: {'; '.join(str(exc).splitlines())}", fields, id=mid))
        except (ValueError, KeyError) as exc:
            return c.put(_error(f"{kind}: {exc}", id=mid))
        except asyncio.TimeoutError:
            return c.put(_error(f"{kind}: the core did not answer in time", id=mid))
        except Exception as exc:  # never let one message take the server down
            log.exception("command %s failed", kind)
            return c.put(_error(f"{kind}: failed: {exc!r}", id=mid))
        c.put({"type": "ack", "of": kind, "id": mid, "result": result})
        if kind in ("button", "tic", "time_scale", "control", "failure", "scenario", "replay", "view3d"):
            self.status_soon()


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
        task = asyncio.create_task(hub.status_loop())
        try:
            yield
        finally:
            task.cancel()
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

    @app.get("/api/status")
    async def api_status():
        hub = state["hub"]
        return JSONResponse(P._clean(await hub.status()))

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
        origin = ws.headers.get("origin")
        if origin is not None and origin not in config.allowed_origin_set():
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
            while not c.closed:
                msg = await ws.receive()
                if msg["type"] == "websocket.disconnect":
                    break
                data = msg.get("text")
                if data is None:
                    data = msg.get("bytes") or b""
                await hub.handle(c, data)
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
    return HostCheck(app, config) if config.loopback else app


def make_uvicorn_config(app, config: ServerConfig, log_level="warning"):
    import uvicorn

    return uvicorn.Config(app, host=config.host, port=config.port, log_level=log_level, lifespan="on",
                          ws_max_size=P.HARD_MAX_FRAME_BYTES, ws_per_message_deflate=False,
                          ws_ping_interval=20.0, ws_ping_timeout=20.0)


def serve(config: ServerConfig, open_browser: bool = False, log_level: str = "warning"):
    """Run the server in this thread until interrupted (python run_sim.py serve)."""
    import threading
    import uvicorn
    import webbrowser

    app = create_app(config)
    server = uvicorn.Server(make_uvicorn_config(app, config, log_level))
    print(f"pilot cockpit:      {config.pilot_url}")
    print(f"instructor station: {config.instructor_url}")
    if config.viser_port is not None:
        print(f"3D view:            http://{config.url_host()}:{config.viser_port}/ (if free; see the status)")
    print(f"scenario {config.scenario}; recording to {config.runs_dir}" if config.runs_dir else "recording off")
    # the lifespan builds the machine before uvicorn listens: on a first start numba compiles its
    # kernels (about half a minute; later starts load them from the cache in a second or two)
    print("starting (the first start compiles the simulation's kernels: about 30 s) ...")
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


__all__ = ["ServerConfig", "create_app", "make_uvicorn_config", "serve"]
