"""The websocket protocol of the cockpit server, declared once (docs/protocol.md explains it).

Client -> server messages are pydantic models with ``extra="forbid"`` and strict types; every
message is checked here, at the edge, before anything reaches the simulation: its size (at most
``MAX_MESSAGE_BYTES``), that it is a text frame, valid JSON without NaN / Infinity, an object
with a known ``type``, and the model (types, ranges, unknown fields). A message that fails
raises ``ProtocolError`` and the server answers ``{"type": "error", "reason": ...}``; nothing
changes. Roles are checked by the server (cockpit/server.py, ``PERMISSIONS``).

Server -> client messages are built by the functions at the bottom (``telemetry_text``,
``hello``) and by the server; their fields are listed in docs/protocol.md.
"""

from __future__ import annotations

import json
import math
from typing import Annotated, Literal, Optional, Union

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, TypeAdapter, ValidationError, model_validator

from sim_core import variables as C
from sim_core.dos.mode_control import BUTTONS
from sim_core.executive import FAILURES, JET_FAILURES, PILOT_INPUTS

PROTOCOL_VERSION = 1
MAX_MESSAGE_BYTES = 64 * 1024  # larger text frames are refused with an error (the connection stays)
HARD_MAX_FRAME_BYTES = 1024 * 1024  # larger frames close the connection (1009), at the websocket layer
ROLES = ("pilot", "instructor", "observer")
TIME_SCALES = (1, 20)

# The 14 meters of the TRFCS control panel (seed 001, "Cockpit Simulator and Display
# Equipment") -> the channel each shows. The TRFCS flies on its temperature sensors, so the
# temperature meter is the nose sensor (T_R) and its rate Tdot_R_s; the pitch damper shows the
# pitch rate the short-period loop damps, the yaw damper the wing sensors' differential rate
# DTdot_R_s that drives the rudder; heading angle is the heading error to the target.
METERS = {
    "temperature": "T_R",
    "temperature_rate": "Tdot_R_s",
    "velocity": "v_fps",
    "acceleration": "nz_g",
    "pitch_damper": "q_dps",
    "yaw_damper": "DTdot_R_s",
    "bank_angle": "bank_deg",
    "heading_angle": "heading_err_deg",
    "elevator_trim": "delta_e_deg",
    "range": "rtg_nm",
    "range_error": "dr_err_nm",
    "cross_range": "crtg_nm",
    "cross_range_error": "cr_err_nm",
    "altitude": "h_ft",
}

# The pilot's two sliders: protocol name -> the executive's input, its travel and unit (the
# travel is the executive's own range, so the edge and the core refuse the same values).
SLIDERS = {
    "tdot_cmd": {"input": "tdot_cmd_R_s", "min": PILOT_INPUTS["tdot_cmd_R_s"][2],
                 "max": PILOT_INPUTS["tdot_cmd_R_s"][3], "step": 0.1, "unit": "degR/s",
                 "description": "temperature-rate program command (manual mode)"},
    "bank_trim": {"input": "bank_trim_deg", "min": PILOT_INPUTS["bank_trim_deg"][2],
                  "max": PILOT_INPUTS["bank_trim_deg"][3], "step": 0.5, "unit": "deg",
                  "description": "bank-angle trim added to the bank command"},
}
CONTROL_MODES = ("auto", "manual")
# the 3D view's camera modes (cockpit/scene3d.py), chase the default; the track ribbon's channels
VIEWS = ("chase", "cockpit", "orbit", "globe")
TRACK_CHANNELS = tuple(v.name for v in C.VARIABLES if v.displayed)


class ProtocolError(Exception):
    def __init__(self, reason: str, fields: dict | None = None, id=None):
        super().__init__(reason)
        self.reason = reason
        self.fields = fields or {}
        self.id = id  # the message's id when it had a usable one (echoed in the error)


Finite = Annotated[float, Field(strict=True, allow_inf_nan=False)]


def _time_scale(v: int) -> int:
    if v not in TIME_SCALES:
        raise ValueError("time scale must be 1 or 20")
    return v


# an int, strictly (Literal[1, 20] would take true for 1)
TimeScaleValue = Annotated[int, Field(strict=True), AfterValidator(_time_scale)]
MsgId = Optional[Union[Annotated[int, Field(strict=True, ge=-(2**53), le=2**53)],
                       Annotated[str, Field(strict=True, max_length=64)]]]
RunId = Annotated[str, Field(strict=True, min_length=1, max_length=128, pattern=r"^[A-Za-z0-9][A-Za-z0-9_.\-]*$")]
ScenarioName = Annotated[str, Field(strict=True, min_length=1, max_length=128, pattern=r"^[A-Za-z0-9][A-Za-z0-9_\-]*$")]


class _Msg(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)
    id: MsgId = None  # optional: echoed in the ack / error that answers the message


class Button(_Msg):
    type: Literal["button"]
    name: Literal[BUTTONS]  # type: ignore[valid-type]


class Tic(_Msg):
    type: Literal["tic"]
    # the values themselves are checked by sim_core.scenario.validate_initial (per field)
    values: dict[Annotated[str, Field(max_length=64)], Finite] = Field(max_length=32)


class Slider(_Msg):
    type: Literal["slider"]
    name: Literal[tuple(SLIDERS)]  # type: ignore[valid-type]
    value: Finite

    @model_validator(mode="after")
    def _travel(self):
        s = SLIDERS[self.name]
        if not s["min"] <= self.value <= s["max"]:
            raise ValueError(f"slider {self.name}: {self.value:g} is outside its travel {s['min']:g}..{s['max']:g}")
        return self


class Control(_Msg):
    type: Literal["control"]
    mode: Literal[CONTROL_MODES]  # type: ignore[valid-type]


class Failure(_Msg):
    type: Literal["failure"]
    name: Literal[FAILURES]  # type: ignore[valid-type]
    jet: Optional[Annotated[int, Field(strict=True, ge=1, le=6)]] = None
    clear: bool = False

    @model_validator(mode="after")
    def _jet(self):
        if self.name in JET_FAILURES and not self.clear and self.jet is None:
            raise ValueError(f"failure {self.name}: needs a jet number 1..6")
        if self.name not in JET_FAILURES and self.jet is not None:
            raise ValueError(f"failure {self.name}: takes no jet number")
        return self


class TimeScale(_Msg):
    type: Literal["time_scale"]
    value: TimeScaleValue


class Takeover(_Msg):
    type: Literal["takeover"]
    active: bool


class Scenario(_Msg):
    type: Literal["scenario"]
    name: ScenarioName


class Recordings(_Msg):
    type: Literal["recordings"]


class Replay(_Msg):
    type: Literal["replay"]
    run: Optional[RunId] = None
    time_scale: TimeScaleValue = 1
    stop: bool = False
    pause: Optional[bool] = None  # the running replay: true pauses it, false resumes it
    seek_s: Optional[Annotated[float, Field(strict=False, ge=0.0, le=1.0e6, allow_inf_nan=False)]] = None

    @model_validator(mode="after")
    def _what(self):
        actions = [self.run is not None, self.stop, self.pause is not None, self.seek_s is not None]
        if sum(actions) != 1:
            raise ValueError("replay: give one of run (to start), stop: true, pause: true/false or seek_s")
        return self


class Rewind(_Msg):
    """The instructor's rewind: stand in HOLD at ``t_s`` of the live session's present flight
    (the first frame boundary at or after it); OP then flies a new branch out from there."""
    type: Literal["rewind"]
    t_s: Finite  # the span is the core's to check (it answers with the flown span)


class TakeoverReplay(_Msg):
    """Take control at the running replay's present instant: a live branch of that recording."""
    type: Literal["takeover_replay"]


class View3D(_Msg):
    """The 3D view's camera mode and/or the channel its track ribbon is coloured by (one view for
    every viewer of the viser page, as its panel's dropdowns are)."""
    type: Literal["view3d"]
    view: Optional[Literal[VIEWS]] = None  # type: ignore[valid-type]
    track_channel: Optional[Literal[TRACK_CHANNELS]] = None  # type: ignore[valid-type]

    @model_validator(mode="after")
    def _what(self):
        if self.view is None and self.track_channel is None:
            raise ValueError("view3d: give view and/or track_channel")
        return self


class Ping(_Msg):
    type: Literal["ping"]


def _channel(name: str) -> str:
    if name not in C.BY_NAME:
        raise ValueError(f"unknown channel {name[:64]!r} (the names of hello.variables)")
    return name


ChannelName = Annotated[str, Field(strict=True, max_length=64), AfterValidator(_channel)]
ChannelList = Annotated[list[ChannelName], Field(max_length=2 * C.N_CHANNELS)]
MAX_RATE_HZ = 1000.0  # above the publication rate (~80 Hz) a subscriber simply gets every frame


class Subscribe(_Msg):
    """This connection's telemetry subscription (Trick's variable server: ``channels`` sets the
    list, ``add`` is var_add, ``rate_hz`` is var_cycle; ``all: true`` returns to the default
    stream, every channel at every frame). cockpit/subscriptions.py applies it."""
    type: Literal["subscribe"]
    channels: Optional[ChannelList] = None
    add: Optional[ChannelList] = None
    rate_hz: Optional[Annotated[float, Field(strict=True, allow_inf_nan=False, gt=0.0, le=MAX_RATE_HZ)]] = None
    all: bool = False

    @model_validator(mode="after")
    def _what(self):
        if self.all and (self.channels is not None or self.add is not None or self.rate_hz is not None):
            raise ValueError("subscribe: all: true goes alone (it returns to every channel at every frame)")
        if not self.all and self.channels is None and self.add is None and self.rate_hz is None:
            raise ValueError("subscribe: give channels, add, rate_hz (or all: true)")
        return self


class HistoryQuery(BaseModel):
    """GET /api/history's query: the live recording's rows by channel and simulated time
    (cockpit/history.py). Query strings are text, so numbers are parsed (not strict), but every
    value is checked and an unknown parameter is refused."""
    model_config = ConfigDict(extra="forbid")
    channels: Optional[Annotated[list[ChannelName], Field(min_length=1, max_length=2 * C.N_CHANNELS)]] = None
    start_s: Annotated[float, Field(ge=0.0, le=1.0e7, allow_inf_nan=False)] = 0.0
    end_s: Optional[Annotated[float, Field(ge=0.0, le=1.0e7, allow_inf_nan=False)]] = None
    flight: Annotated[int, Field(ge=-10_000, le=10_000)] = -1

    @model_validator(mode="before")
    @classmethod
    def _split(cls, data):
        if isinstance(data, dict) and isinstance(data.get("channels"), str):
            data = {**data, "channels": [c.strip() for c in data["channels"].split(",") if c.strip()]}
        return data

    @model_validator(mode="after")
    def _span(self):
        if self.end_s is not None and self.end_s < self.start_s:
            raise ValueError(f"end_s ({self.end_s:g}) is before start_s ({self.start_s:g})")
        return self


def parse_history_query(params: dict) -> HistoryQuery:
    """The query parameters of /api/history (each given once) -> HistoryQuery, or
    ProtocolError(reason, fields)."""
    try:
        return HistoryQuery.model_validate(params)
    except ValidationError as exc:
        reason, fields = _reason(exc)
        raise ProtocolError(f"history: {reason}", fields) from None


class Debug(_Msg):
    """Test hooks, accepted only when the server runs with --test-hooks (instructor only)."""
    type: Literal["debug"]
    action: Literal["state_hash", "inject_nan", "inject_exception", "stats", "predictor_state", "predictor_on",
                    "predictor_off"]


ClientMessage = Annotated[Union[Button, Tic, Slider, Control, Failure, TimeScale, Takeover, Scenario, Recordings,
                                Replay, Rewind, TakeoverReplay, View3D, Ping, Debug, Subscribe],
                          Field(discriminator="type")]
_ADAPTER = TypeAdapter(ClientMessage)
MESSAGE_TYPES = ("button", "tic", "slider", "control", "failure", "time_scale", "takeover", "scenario",
                 "recordings", "replay", "rewind", "takeover_replay", "view3d", "ping", "debug", "subscribe")


def _no_constants(name):
    raise ValueError(f"{name} is not allowed (numbers must be finite)")


def _reason(exc: ValidationError) -> tuple[str, dict]:
    fields = {}
    for err in exc.errors(include_url=False):
        loc = [str(p) for p in err["loc"]]
        if loc and loc[0] in MESSAGE_TYPES:  # the discriminator's branch name
            loc = loc[1:]
        key = ".".join(loc) or "message"
        msg = err["msg"]
        if msg.startswith("Value error, "):
            msg = msg[len("Value error, "):]
        fields.setdefault(key, msg)
    reason = "; ".join(f"{k}: {v}" for k, v in list(fields.items())[:6])
    return reason, fields


def parse_client_message(data) -> BaseModel:
    """A websocket frame (str for text, bytes for binary) -> a validated message model, or
    ProtocolError(reason, fields)."""
    if isinstance(data, (bytes, bytearray, memoryview)):
        raise ProtocolError("binary frames are not accepted: send JSON text")
    if not isinstance(data, str):
        raise ProtocolError("empty frame")
    if len(data) > MAX_MESSAGE_BYTES or len(data.encode("utf-8", "surrogatepass")) > MAX_MESSAGE_BYTES:
        raise ProtocolError(f"message too large (over {MAX_MESSAGE_BYTES} bytes)")
    try:
        obj = json.loads(data, parse_constant=_no_constants)
    except (ValueError, RecursionError) as exc:
        raise ProtocolError(f"not valid JSON: {str(exc)[:120]}") from None
    if not isinstance(obj, dict):
        raise ProtocolError("a message must be a JSON object with a 'type'")
    mid = obj.get("id")
    if isinstance(mid, bool) or not (isinstance(mid, int) and abs(mid) <= 2**53 or isinstance(mid, str) and len(mid) <= 64):
        mid = None
    kind = obj.get("type")
    if not isinstance(kind, str) or kind not in MESSAGE_TYPES:
        shown = kind if isinstance(kind, str) else type(kind).__name__
        raise ProtocolError(f"unknown message type {str(shown)[:40]!r} (one of {', '.join(MESSAGE_TYPES)})", id=mid)
    try:
        return _ADAPTER.validate_python(obj)
    except ValidationError as exc:
        reason, fields = _reason(exc)
        raise ProtocolError(f"{kind}: {reason}", fields, id=mid) from None
    except RecursionError:
        raise ProtocolError(f"{kind}: message nested too deeply", id=mid) from None


# ------------------------------------------------------------------------- server -> client


CHANNEL_INDEX = {name: i for i, name in enumerate(C.CHANNEL_NAMES)}


def _finite(v: float):
    return v if math.isfinite(v) else None


def telemetry_text(frame: dict, channels: tuple | None = None) -> str:
    """The telemetry message of one published frame: every channel of the dictionary by name
    (a non-finite value as null), or only ``channels`` (a subscription: cockpit/subscriptions.py),
    ``t_s``, ``mode`` as its name, ``seq`` (the frame counter) and ``wall_s`` (the server's
    monotonic clock when it was published)."""
    row = frame["row"]
    msg = {"type": "telemetry"}
    if channels is None:
        for name, v in zip(C.CHANNEL_NAMES, row.tolist()):
            msg[name] = v if math.isfinite(v) else None
    else:
        msg["t_s"] = msg["mode"] = None  # first, as in every subscribed message; set below
        for name in channels:
            if name not in ("t_s", "mode"):
                v = float(row[CHANNEL_INDEX[name]])
                msg[name] = v if math.isfinite(v) else None
    msg["t_s"] = frame["t_s"]
    msg["mode"] = frame["mode"]
    msg["seq"] = frame.get("seq", 0)
    msg["wall_s"] = frame.get("wall_s", 0.0)
    return json.dumps(msg, separators=(",", ":"), allow_nan=False)


def variable_table() -> list[dict]:
    return [{"name": v.name, "unit": v.unit, "description": v.description, "display_min": v.display_min,
             "display_max": v.display_max, "limit_min": v.limit_min, "limit_max": v.limit_max,
             "displayed": v.displayed, "symbol": v.symbol} for v in C.VARIABLES]


def dumps(msg: dict) -> str:
    """Server messages: JSON without NaN (replaced by null)."""
    try:
        return json.dumps(msg, separators=(",", ":"), allow_nan=False)
    except ValueError:
        return json.dumps(_clean(msg), separators=(",", ":"), allow_nan=False)


def _clean(x):
    if isinstance(x, float):
        return _finite(x)
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    return x


__all__ = ["CONTROL_MODES", "HistoryQuery", "MAX_MESSAGE_BYTES", "MAX_RATE_HZ", "METERS", "ProtocolError", "ROLES",
           "SLIDERS", "Subscribe", "TIME_SCALES", "parse_client_message", "parse_history_query", "telemetry_text",
           "variable_table"]
