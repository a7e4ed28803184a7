// The websocket client shared by the pilot cockpit and the instructor console (docs/protocol.md):
// one connection to /ws?role=...&token=..., reconnected with exponential backoff (0.5 s doubling
// to 8 s, with jitter) whenever it drops, so a page survives a server restart without a reload.
// Messages are dispatched by their "type" to handlers registered with on(type, fn).
"use strict";

(function () {
  const trfcs = (window.trfcs = window.trfcs || {});

  class Client {
    constructor(role) {
      this.role = role;
      const q = new URLSearchParams(location.search);
      this.token = q.get("token") || "";
      this.handlers = {};
      this.ws = null;
      this.state = "connecting"; // connecting | open | closed
      this.delay = 500;
      this.connects = 0;
      this.lastMessage = 0;
      this.hello = null;
      this._timer = null;
    }

    on(type, fn) {
      (this.handlers[type] = this.handlers[type] || []).push(fn);
      return this;
    }

    _emit(type, msg) {
      for (const fn of this.handlers[type] || []) {
        try {
          fn(msg);
        } catch (e) {
          console.error(`handler for ${type}:`, e);
        }
      }
    }

    url() {
      const proto = location.protocol === "https:" ? "wss:" : "ws:";
      const q = new URLSearchParams({ role: this.role });
      if (this.token) q.set("token", this.token);
      return `${proto}//${location.host}/ws?${q}`;
    }

    connect() {
      clearTimeout(this._timer);
      this._setState("connecting");
      let ws;
      try {
        ws = new WebSocket(this.url());
      } catch (e) {
        this._retry();
        return;
      }
      this.ws = ws;
      ws.onopen = () => {
        this.delay = 500;
        this.connects += 1;
        this._setState("open");
      };
      ws.onmessage = (ev) => {
        this.lastMessage = performance.now();
        let msg;
        try {
          msg = JSON.parse(ev.data);
        } catch (e) {
          return;
        }
        if (msg.type === "hello") this.hello = msg;
        this._emit(msg.type, msg);
        this._emit("*", msg);
      };
      ws.onclose = () => {
        if (this.ws !== ws) return;
        this.ws = null;
        this._setState("closed");
        this._retry();
      };
      ws.onerror = () => {}; // onclose follows; the retry is scheduled there
    }

    _retry() {
      const wait = this.delay * (0.8 + 0.4 * Math.random());
      this.delay = Math.min(this.delay * 2, 8000);
      this.nextRetry = performance.now() + wait;
      this._timer = setTimeout(() => this.connect(), wait);
    }

    _setState(s) {
      this.state = s;
      this._emit("connection", { state: s, connects: this.connects });
    }

    send(msg) {
      if (!this.ws || this.ws.readyState !== WebSocket.OPEN) return false;
      this.ws.send(JSON.stringify(msg));
      return true;
    }
  }

  // ------------------------------------------------------------------ the variable dictionary
  // hello.variables: a list (or a mapping by name) of {name, unit, description, display_min,
  // display_max, limit_min, limit_max}
  function dictionary(hello) {
    const out = {};
    const vars = hello && hello.variables;
    if (Array.isArray(vars)) for (const v of vars) out[v.name] = v;
    else if (vars) for (const [name, v] of Object.entries(vars)) out[name] = Object.assign({ name }, v);
    return out;
  }

  // the fallback meter wiring, used only if hello carries no "meters"
  const DEFAULT_METERS = {
    temperature: "T_R", temperature_rate: "Tdot_R_s", velocity: "v_fps", acceleration: "nz_g",
    pitch_damper: "q_dps", yaw_damper: "DTdot_R_s", bank_angle: "bank_deg", heading_angle: "heading_err_deg",
    elevator_trim: "delta_e_deg", range: "rtg_nm", range_error: "dr_err_nm", cross_range: "crtg_nm",
    cross_range_error: "cr_err_nm", altitude: "h_ft",
  };
  const METER_ORDER = Object.keys(DEFAULT_METERS);

  function meterChannel(hello, meter) {
    const m = hello && hello.meters && hello.meters[meter];
    if (!m) return DEFAULT_METERS[meter];
    return typeof m === "string" ? m : m.channel || m.name || DEFAULT_METERS[meter];
  }

  function exceeded(v, value) {
    if (!v || value === null || value === undefined || !isFinite(value)) return false;
    return (v.limit_max !== null && v.limit_max !== undefined && value > v.limit_max) ||
      (v.limit_min !== null && v.limit_min !== undefined && value < v.limit_min);
  }

  const UNIT_TEXT = { degR: "°R", "degR/s": "°R/s", deg: "°", "deg/s": "°/s", "ft/s": "ft/s", nmi: "n mi",
    "lbf/ft^2": "lb/ft²", "slug/ft^3": "slug/ft³", "BTU/(ft^2 s)": "BTU/ft²s", "BTU/ft^2": "BTU/ft²" };
  const unitText = (u) => (u in UNIT_TEXT ? UNIT_TEXT[u] : u || "");

  // a value for a readout: about four significant figures, thin-space thousands
  function fmt(x, digits) {
    if (x === null || x === undefined || typeof x !== "number" || !isFinite(x)) return "—";
    const a = Math.abs(x);
    let s;
    if (digits !== undefined) s = x.toFixed(digits);
    else if (a >= 10000) s = x.toFixed(0);
    else if (a >= 1000) s = x.toFixed(0);
    else if (a >= 100) s = x.toFixed(1);
    else if (a >= 10) s = x.toFixed(2);
    else s = x.toFixed(2);
    if (a >= 10000) s = s.replace(/\B(?=(\d{3})+(?!\d))/g, "\u2009");
    return s.replace("-", "\u2212");
  }

  function fmtTime(t) {
    if (typeof t !== "number" || !isFinite(t)) return "—";
    return t.toFixed(1);
  }

  // the connection pill in the header
  function bindConnection(client, el) {
    client.on("connection", ({ state }) => {
      el.dataset.state = state;
      el.textContent = state === "open" ? "connected" : state === "connecting" ? "connecting…" : "reconnecting…";
      document.body.classList.toggle("offline", state !== "open");
    });
  }

  // per-render timings: a ring of the last 4096 render durations (ms) and long tasks seen
  const perf = { samples: new Float64Array(4096), n: 0, longTasks: 0 };
  function timed(fn) {
    const t0 = performance.now();
    fn();
    const dt = performance.now() - t0;
    perf.samples[perf.n % perf.samples.length] = dt;
    perf.n += 1;
  }
  try {
    new PerformanceObserver((list) => (perf.longTasks += list.getEntries().length)).observe({ entryTypes: ["longtask"] });
  } catch (e) { /* not supported */ }
  function perfStats() {
    const n = Math.min(perf.n, perf.samples.length);
    const a = Array.from(perf.samples.subarray(0, n)).sort((x, y) => x - y);
    const q = (p) => (n ? a[Math.min(n - 1, Math.floor(p * n))] : null);
    return { renders: perf.n, p50_ms: q(0.5), p99_ms: q(0.99), max_ms: n ? a[n - 1] : null, long_tasks: perf.longTasks };
  }
  function perfReset() {
    perf.n = 0;
    perf.longTasks = 0;
  }

  // a run's telemetry.csv (GET /api/runs/RUN/telemetry.csv) as {channel: [numbers]} (mode: NaN)
  function parseTelemetryCsv(text) {
    const lines = text.trim().split("\n");
    const head = lines[0].split(",");
    const cols = head.map(() => []);
    for (let i = 1; i < lines.length; i++) {
      const cells = lines[i].split(",");
      for (let j = 0; j < head.length; j++) cols[j].push(Number(cells[j]));
    }
    const ch = {};
    head.forEach((h, j) => (ch[h] = cols[j]));
    return ch;
  }

  Object.assign(trfcs, { Client, parseTelemetryCsv, dictionary, meterChannel, METER_ORDER, DEFAULT_METERS, exceeded, unitText, fmt,
    fmtTime, bindConnection, timed, perfStats, perfReset, telemetryCount: 0 });
})();
