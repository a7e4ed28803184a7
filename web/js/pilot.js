// The pilot's cockpit: fourteen meters, the oscilloscope attitude display, the two sliders, the
// auto/manual switch, the mode lamps and the 3D view. Telemetry is applied once per animation
// frame (the latest message wins); each render is timed (window.trfcs.perfStats()).
"use strict";

(function () {
  const trfcs = window.trfcs;
  const $ = (s, r = document) => r.querySelector(s);
  const $$ = (s, r = document) => Array.from(r.querySelectorAll(s));

  const client = new trfcs.Client("pilot");
  trfcs.client = client;
  trfcs.bindConnection(client, $("[data-connection]"));

  const scope = new trfcs.Oscilloscope($('[data-display="oscilloscope"]'));
  trfcs.scope = scope;
  // test and screenshot hook: draw the figure at an attitude, persistence settled, and keep it
  // there (telemetry no longer moves the display until drawOscilloscope(null) releases it)
  let scopeOverride = null;
  trfcs.drawOscilloscope = (alpha, bank) => {
    if (alpha === null || alpha === undefined) {
      scopeOverride = null;
      return;
    }
    scopeOverride = [Number(alpha), Number(bank || 0)];
    scope.drawSettled(scopeOverride[0], scopeOverride[1]);
  };

  // the panel's layout: heating and trajectory, the control loops, the guidance read-outs
  const DISPLAY_ORDER = ["temperature", "temperature_rate", "velocity", "altitude", "acceleration",
    "pitch_damper", "yaw_damper", "elevator_trim", "bank_angle", "heading_angle",
    "range", "range_error", "cross_range", "cross_range_error"];
  // the annunciator: one lamp per limited channel, lit while it is past its limit
  const ANNUNCIATORS = [["Ts_R", "STAG TEMP"], ["T_R", "NOSE TEMP"], ["nz_g", "LOAD"], ["qbar_psf", "Q"], ["alpha_deg", "ALPHA"], ["h_ft", "ALT"]];
  let annunciators = [];
  let dict = {};
  let meters = {};
  let latest = null;
  let pending = false;
  let control = "auto";
  const sliderSpec = { tdot_cmd: { min: -20, max: 20, step: 0.1 }, bank_trim: { min: -60, max: 60, step: 0.5 } };

  // ------------------------------------------------------------------------------- hello
  client.on("hello", (h) => {
    dict = trfcs.dictionary(h);
    buildMeters(h);
    setText($('[data-readout="role"]'), h.role || "");
    document.body.dataset.role = h.role || "";
    if (h.note) flash(h.note);
    if (h.status) onStatus(h.status);
    if (h.scene3d) showViewMode(h.scene3d);
    if (h.sliders) configureSliders(h.sliders);
    if (h.control) setControl(h.control, false);
    const frame = $('[data-view="viser"]');
    viserUrl = h.viser_url || null;
    if (h.viser_url && !view3d) {
      $("[data-view-placeholder]").textContent = "3D view hidden (it shares this page's processor)";
    } else if (h.viser_url) {
      let url = h.viser_url;
      try {
        const u = new URL(url, location.href);
        if (["127.0.0.1", "localhost", "0.0.0.0"].includes(u.hostname)) u.hostname = location.hostname;
        url = u.toString();
      } catch (e) { /* keep as given */ }
      if (frame.getAttribute("src") !== url) frame.setAttribute("src", url);
      $("[data-view-placeholder]").hidden = true;
    } else {
      $("[data-view-placeholder]").textContent = "3D view not offered by this server";
    }
  });

  function buildMeters(h) {
    const box = $("#meters");
    const names = DISPLAY_ORDER;
    const key = names.map((m) => trfcs.meterChannel(h, m)).join(",") + JSON.stringify(names.map((m) => dict[trfcs.meterChannel(h, m)]));
    if (box.dataset.key === key) return; // same dictionary after a reconnect: keep the meters
    box.dataset.key = key;
    box.innerHTML = "";
    meters = {};
    for (const m of names) {
      const ch = trfcs.meterChannel(h, m);
      const v = dict[ch] || { name: ch, unit: "", description: ch, display_min: 0, display_max: 1 };
      const div = document.createElement("div");
      div.dataset.meter = m;
      div.dataset.channel = ch;
      box.appendChild(div);
      meters[m] = { meter: new trfcs.Meter(div, m, v), channel: ch };
    }
    const ann = document.createElement("div");
    ann.className = "annunciator";
    ann.setAttribute("data-annunciator", "");
    ann.innerHTML = '<div class="meter-title">Limits</div><div class="ann-grid"></div>';
    const grid = ann.querySelector(".ann-grid");
    annunciators = [];
    for (const [ch, text] of ANNUNCIATORS) {
      const v = dict[ch];
      if (!v || (v.limit_min == null && v.limit_max == null)) continue;
      const cell = document.createElement("div");
      cell.className = "ann";
      cell.dataset.channel = ch;
      const lim = v.limit_max != null ? `≤ ${trfcs.fmt(v.limit_max, 0)}` : `≥ ${trfcs.fmt(v.limit_min, 0)}`;
      const both = v.limit_min != null && v.limit_max != null ? `${trfcs.fmt(v.limit_min, 0)}–${trfcs.fmt(v.limit_max, 0)}` : lim;
      cell.innerHTML = `<b>${text}</b><small>${both} ${trfcs.unitText(v.unit)}</small>`;
      cell.title = `${v.description}: lit while past its limit`;
      grid.appendChild(cell);
      annunciators.push({ cell, v, on: false });
    }
    box.appendChild(ann);
  }

  // ---------------------------------------------------------------- the predictor's end point
  // a `footprint` message (docs/protocol.md): where the present controls (bank held, alpha as
  // the message's `alpha` says: the TRFCS's program or held) end the entry, as its miss distance from the target; the box appears with the first one
  let predictedBox = null;
  client.on("footprint", (f) => {
    const cur = f.current;
    if (!cur) return;
    if (!predictedBox) {
      const holder = $(".readouts");
      if (!holder) return;
      const box = document.createElement("div");
      box.className = "readout-box wide";
      box.title = "predicted end of entry with the present bank held and alpha on the TRFCS program (held in fixed mode): the predictor, fast time";
      box.innerHTML = '<label>predicted end</label><output data-readout="predicted_end">—</output>';
      holder.appendChild(box);
      predictedBox = $("output", box);
    }
    const ok = typeof cur.miss_nm === "number" && isFinite(cur.miss_nm);
    setText(predictedBox, ok ? `${trfcs.fmt(cur.miss_nm, 0)} nmi` : "—");
    predictedBox.title = ok ? `${cur.lat_deg.toFixed(2)}°, ${cur.lon_deg.toFixed(2)}° at T = ${Math.round(cur.t_s)} s (from T = ${Math.round(f.t_s)} s)` : "";
  });

  // ------------------------------------------------------------------------------ telemetry
  client.on("telemetry", (msg) => {
    latest = msg;
    trfcs.telemetryCount += 1;
    if (!pending) {
      pending = true;
      requestAnimationFrame(frameTick);
    }
  });

  let lastMode = null;
  function frameTick() {
    pending = false;
    pollGamepad();
    if (!latest) return;
    trfcs.timed(render);
  }

  function render() {
    const t = latest;
    for (const name in meters) {
      const m = meters[name];
      m.meter.update(t[m.channel]);
    }
    for (const a of annunciators) {
      const on = trfcs.exceeded(a.v, t[a.v.name]);
      if (on !== a.on) {
        a.on = on;
        a.cell.classList.toggle("on", on);
      }
    }
    if (!scopeOverride) scope.setAttitude(num(t.alpha_deg, scope.alpha), num(t.bank_deg, scope.bank));
    scope.render();
    setText($('[data-readout="t_s"]'), trfcs.fmtTime(t.t_s));
    if (t.mode !== lastMode) {
      lastMode = t.mode;
      setMode(t.mode);
    }
  }
  // keep the phosphor decaying even when telemetry pauses (HOLD sends the same values)
  setInterval(() => {
    if (!pending && scope.dirty > 0) scope.render();
  }, 100);

  const num = (x, d) => (typeof x === "number" && isFinite(x) ? x : d);
  function setText(el, s) {
    if (el && el.textContent !== s) el.textContent = s;
  }

  function setMode(mode) {
    const name = typeof mode === "string" ? mode : String(mode);
    setText($('[data-readout="mode"]'), name || "—");
    for (const l of $$(".lamp[data-lamp]")) {
      const k = l.dataset.lamp;
      if (k === "IC" || k === "OP" || k === "HOLD") l.classList.toggle("on", k === name);
    }
    document.body.dataset.mode = name;
  }

  // --------------------------------------------------------------------------------- status
  client.on("status", onStatus);
  function onStatus(s) {
    if (s.mode) setMode(s.mode);
    if (s.sliders) {
      for (const [name, v] of Object.entries(s.sliders)) {
        const input = $(`[data-slider="${name}"]`);
        // follow the machine's value unless the pilot is moving this slider
        if (input && num(v) && document.activeElement !== input && (!lastSent[name] || performance.now() - lastSent[name] > 1500)) {
          if (Math.abs(Number(input.value) - v) > 1e-9) { input.value = String(v); showSlider(name); }
        }
      }
    }
    const ts = s.time_scale;
    if (ts) {
      setText($('[data-readout="time_scale"]'), `${ts}×`);
      $('[data-lamp="TS"]').classList.toggle("on", Number(ts) === 20);
    }
    if (s.control) setControl(s.control, false);
    if (s.takeover !== undefined) document.body.classList.toggle("taken-over", !!s.takeover);
    if (s.scene3d) showViewMode(s.scene3d);
  }
  client.on("takeover", (m) => {
    document.body.classList.toggle("taken-over", !!m.active);
    flash(m.active ? "the instructor has taken over the controls" : "the controls are yours again");
  });

  client.on("printout", () => {
    const l = $('[data-lamp="DUMP"]');
    l.classList.add("on");
    clearTimeout(l._t);
    l._t = setTimeout(() => l.classList.remove("on"), 1200);
  });

  const msgEl = $("[data-message]");
  function flash(text) {
    msgEl.textContent = text;
    msgEl.classList.add("show");
    clearTimeout(msgEl._t);
    msgEl._t = setTimeout(() => msgEl.classList.remove("show"), 5000);
  }
  client.on("error", (e) => {
    msgEl.textContent = e.reason || "refused";
    msgEl.classList.add("show");
    clearTimeout(msgEl._t);
    msgEl._t = setTimeout(() => msgEl.classList.remove("show"), 5000);
  });

  // ------------------------------------------------------------------------- auto / manual
  function setControl(mode, send) {
    if (mode !== "auto" && mode !== "manual") {
      setText($('[data-readout="control"]'), String(mode).toUpperCase());
      return;
    }
    control = mode;
    for (const b of $$("[data-control]")) b.setAttribute("aria-checked", String(b.dataset.control === mode));
    setText($('[data-readout="control"]'), mode.toUpperCase());
    document.body.dataset.control = mode;
    setText($('[data-note="control"]'), mode === "manual"
      ? "you fly the temperature-rate program: null the range errors"
      : "the guidance flies the temperature-rate program");
    if (send) {
      client.send({ type: "control", mode });
      if (mode === "manual") for (const name of Object.keys(sliderSpec)) sendSlider(name, true);
    }
  }
  for (const b of $$("[data-control]")) b.addEventListener("click", () => setControl(b.dataset.control, true));

  // -------------------------------------------------------------------------------- sliders
  function configureSliders(spec) {
    for (const [name, s] of Object.entries(spec)) {
      const input = $(`[data-slider="${name}"]`);
      if (!input) continue;
      const lo = num(s.min, num(s.lo, -1)), hi = num(s.max, num(s.hi, 1));
      sliderSpec[name] = { min: lo, max: hi, step: num(s.step, (hi - lo) / 400) };
      input.min = lo;
      input.max = hi;
      input.step = sliderSpec[name].step;
      const sc = $(`[data-slider-scale="${name}"]`);
      if (sc) sc.innerHTML = `<span>${trfcs.fmt(lo, 0)}</span><span>0</span><span>+${trfcs.fmt(hi, 0)}</span>`;
      showSlider(name);
    }
  }

  const lastSent = {};
  const sendTimer = {};
  function sendSlider(name, now) {
    const input = $(`[data-slider="${name}"]`);
    const value = Number(input.value);
    const t = performance.now();
    const go = () => {
      lastSent[name] = performance.now();
      client.send({ type: "slider", name, value });
    };
    clearTimeout(sendTimer[name]);
    if (now || !lastSent[name] || t - lastSent[name] > 50) go();
    else sendTimer[name] = setTimeout(go, 50); // at most 20 messages a second, the last one always sent
  }

  function showSlider(name) {
    const input = $(`[data-slider="${name}"]`);
    const s = sliderSpec[name];
    const frac = (Number(input.value) - s.min) / (s.max - s.min);
    input.style.setProperty("--fill", `${(frac * 100).toFixed(1)}%`);
    setText($(`[data-slider-value="${name}"]`), trfcs.fmt(Number(input.value), s.step < 0.1 ? 2 : 1));
    input.setAttribute("aria-valuetext", `${input.value}`);
  }

  function nudge(input, delta) {
    const name = input.dataset.slider;
    const s = sliderSpec[name];
    let v = Number(input.value) + delta;
    v = Math.max(s.min, Math.min(s.max, Math.round(v / s.step) * s.step));
    input.value = String(Number(v.toFixed(6)));
    showSlider(name);
    sendSlider(name);
  }

  for (const input of $$("[data-slider]")) {
    const name = input.dataset.slider;
    input.addEventListener("input", () => {
      showSlider(name);
      sendSlider(name);
    });
    input.addEventListener("keydown", (e) => {
      const s = sliderSpec[name];
      const fine = s.step, coarse = (s.max - s.min) / 20;
      const map = { ArrowRight: fine, ArrowUp: fine, ArrowLeft: -fine, ArrowDown: -fine, PageUp: coarse, PageDown: -coarse };
      if (e.key in map) {
        e.preventDefault();
        nudge(input, map[e.key] * (e.shiftKey ? 10 : 1));
      } else if (e.key === "Home") {
        e.preventDefault();
        input.value = "0";
        showSlider(name);
        sendSlider(name, true);
      }
    });
    input.addEventListener("dblclick", () => {
      input.value = "0";
      showSlider(name);
      sendSlider(name, true);
    });
  }

  // -------------------------------------------------------------------------------- gamepad
  // left stick Y: temperature-rate command (rate of change, full deflection = full travel in
  // 2 s); right stick X (or left X): bank trim; button 0 toggles auto / manual.
  let lastPad = 0;
  let padButton = false;
  function pollGamepad() {
    if (!navigator.getGamepads) return;
    const pads = navigator.getGamepads();
    const pad = pads && Array.from(pads).find((p) => p && p.connected);
    $("[data-gamepad]").hidden = !pad;
    if (!pad) return;
    const now = performance.now();
    const dt = lastPad ? Math.min(0.1, (now - lastPad) / 1000) : 0;
    lastPad = now;
    const dz = (x) => (Math.abs(x) < 0.12 ? 0 : x);
    const axes = pad.axes || [];
    const drive = (name, axis) => {
      if (!axis) return;
      const s = sliderSpec[name];
      nudge($(`[data-slider="${name}"]`), axis * dt * (s.max - s.min) / 2);
    };
    drive("tdot_cmd", -dz(axes[1] || 0));
    drive("bank_trim", dz(axes.length > 2 ? axes[2] : axes[0] || 0));
    const b0 = pad.buttons && pad.buttons[0] && pad.buttons[0].pressed;
    if (b0 && !padButton) setControl(control === "auto" ? "manual" : "auto", true);
    padButton = !!b0;
    if (!pending) {
      pending = true;
      requestAnimationFrame(frameTick);
    }
  }
  window.addEventListener("gamepadconnected", () => {
    if (!pending) {
      pending = true;
      requestAnimationFrame(frameTick);
    }
  });

  // the 3D view: on unless ?view3d=off (or hidden with its button); the iframe's WebGL shares
  // the page's renderer, so a machine without a GPU may want it off
  let viserUrl = null;
  let view3d = new URLSearchParams(location.search).get("view3d") !== "off";
  const viewBtn = $('[data-action="view3d"]');
  viewBtn.textContent = view3d ? "hide" : "show";
  viewBtn.addEventListener("click", () => {
    view3d = !view3d;
    viewBtn.textContent = view3d ? "hide" : "show";
    const frame = $('[data-view="viser"]');
    const ph = $("[data-view-placeholder]");
    if (!view3d) {
      frame.removeAttribute("src");
      frame.hidden = true;
      ph.hidden = false;
      ph.textContent = "3D view hidden";
    } else if (viserUrl) {
      frame.hidden = false;
      ph.hidden = true;
      const u = new URL(viserUrl, location.href);
      if (["127.0.0.1", "localhost", "0.0.0.0"].includes(u.hostname)) u.hostname = location.hostname;
      frame.setAttribute("src", u.toString());
    }
  });

  // the 3D view's camera mode (one for every viewer: the viser panel's "view" dropdown is the same
  // setting); the select follows the server's status unless the pilot has just changed it
  const viewSelect = $("[data-view-mode]");
  let viewSentAt = 0;
  function showViewMode(sc) {
    viewSelect.disabled = !sc.running;
    if (sc.view && viewSelect.value !== sc.view && document.activeElement !== viewSelect &&
        performance.now() - viewSentAt > 1500) viewSelect.value = sc.view;
    viewSelect.dataset.current = sc.view || "";
  }
  viewSelect.addEventListener("change", () => {
    viewSentAt = performance.now();
    client.send({ type: "view3d", view: viewSelect.value });
  });

  // first paint of the scope before any telemetry
  scope.drawSettled(0, 0);
  client.connect();
})();
