// The instructor's console: mode-control pushbuttons, TIC, failures, takeover and time scale,
// scenarios, strip charts (uPlot, over simulated time), X-Y plots, the teletype, limit
// exceedances, pacing, clients and recordings.
"use strict";

(function () {
  const trfcs = window.trfcs;
  const $ = (s, r = document) => r.querySelector(s);
  const $$ = (s, r = document) => Array.from(r.querySelectorAll(s));
  const num = (x) => typeof x === "number" && isFinite(x);
  const esc = (s) => String(s).replace(/[&<>"]/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;" })[c]);

  const client = new trfcs.Client("instructor");
  trfcs.client = client;
  trfcs.bindConnection(client, $("[data-connection]"));

  let dict = {};
  let mode = null;
  let legal = null;
  let latest = null;
  let pending = false;
  let timeScale = 1;

  // ============================================================== pushbuttons and refusals
  const refusal = $("[data-refusal]");
  function showRefusal(text, kind) {
    refusal.textContent = text;
    refusal.dataset.kind = kind || "error";
    refusal.classList.add("show");
    clearTimeout(refusal._t);
    refusal._t = setTimeout(() => refusal.classList.remove("show"), 8000);
  }
  let lastPressed = null;
  for (const b of $$("[data-button]")) {
    b.addEventListener("click", () => {
      const name = b.dataset.button;
      if (name === "TIC") return submitTic();
      lastPressed = { name, at: performance.now() };
      if (!client.send({ type: "button", name })) showRefusal("not connected: the press was not sent");
      b.classList.add("pressed");
      setTimeout(() => b.classList.remove("pressed"), 160);
    });
  }

  function setMode(m) {
    if (m === undefined || m === null) return;
    m = String(m);
    if (m === mode) return;
    mode = m;
    $('[data-readout="mode"]').textContent = m;
    document.body.dataset.mode = m;
    for (const l of $$(".lamp[data-lamp]")) if (["IC", "OP", "HOLD"].includes(l.dataset.lamp)) l.classList.toggle("on", l.dataset.lamp === m);
    for (const b of $$("[data-button]")) {
      const k = b.dataset.button;
      if (["IC", "OP", "HOLD", "TRA", "DA_TEST"].includes(k)) b.classList.toggle("lit", k === m);
    }
    if (m === "IC") $("[data-form=tic]").classList.remove("stale");
  }
  function setLegal(list) {
    if (!Array.isArray(list)) return;
    legal = list;
    for (const b of $$("[data-button]")) {
      const ok = list.includes(b.dataset.button);
      b.classList.toggle("illegal", !ok);
      b.title = ok ? "" : `not legal in ${mode || "this mode"}`;
    }
  }
  function setTimeScale(ts) {
    if (!ts) return;
    timeScale = Number(ts);
    $('[data-readout="time_scale"]').textContent = `${timeScale}×`;
    $('[data-lamp="TS"]').classList.toggle("on", timeScale === 20);
    $('[data-button="TS"]').classList.toggle("lit", timeScale === 20);
    for (const b of $$("[data-time-scale]")) b.classList.toggle("active", Number(b.dataset.timeScale) === timeScale);
  }

  // ====================================================================== the TIC form
  const TIC_FIELDS = [
    ["altitude_ft", "altitude", "ft", 0, 5.0e6, 400000],
    ["velocity_fps", "velocity (relative)", "ft/s", 0, 1.0e5, 25000],
    ["flight_path_deg", "flight-path angle", "deg", -90, 90, -1],
    ["heading_deg", "heading (from east)", "deg", -360, 360, 30],
    ["latitude_deg", "latitude (geocentric)", "deg", -89, 89, 0],
    ["longitude_deg", "longitude", "deg", -360, 360, -120],
    ["alpha_deg", "angle of attack", "deg", -180, 180, 40],
    ["beta_deg", "sideslip", "deg", -90, 90, 0],
    ["bank_deg", "bank angle", "deg", -180, 180, 0],
  ];
  const TIC_FROM_TELEMETRY = { altitude_ft: "h_ft", velocity_fps: "v_fps", flight_path_deg: "gamma_deg",
    heading_deg: "sigma_deg", latitude_deg: "lat_deg", longitude_deg: "lon_deg", alpha_deg: "alpha_deg",
    beta_deg: "beta_deg", bank_deg: "bank_deg" };
  function buildTic(spec) {
    const box = $("[data-tic-fields]");
    box.innerHTML = "";
    for (const f of spec) {
      const [key, label, unit, lo, hi] = f;
      const row = document.createElement("div");
      row.className = "tic-row";
      row.innerHTML = `<label for="tic-${key}">${esc(label)}</label>
        <div class="tic-input"><input id="tic-${key}" name="${key}" data-tic="${key}" inputmode="decimal" autocomplete="off"
          data-lo="${lo}" data-hi="${hi}" aria-describedby="tic-err-${key}"><span class="u">${esc(trfcs.unitText(unit))}</span></div>
        <div class="tic-range">${trfcs.fmt(lo, 0)} … ${trfcs.fmt(hi, 0)}</div>
        <div class="field-error" id="tic-err-${key}" data-field-error="${key}" role="alert"></div>`;
      box.appendChild(row);
      row.querySelector("input").value = f[5];
      row.querySelector("input").addEventListener("input", (e) => validateField(e.target));
    }
  }
  function validateField(input) {
    const key = input.dataset.tic;
    const err = $(`[data-field-error="${key}"]`);
    const s = input.value.trim().replace("\u2212", "-");
    const lo = Number(input.dataset.lo), hi = Number(input.dataset.hi);
    let msg = "";
    if (s === "") msg = "required";
    else if (!/^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$/.test(s)) msg = "not a number";
    else {
      const v = Number(s);
      if (!isFinite(v)) msg = "not a number";
      else if (v < lo || v > hi) msg = `out of range ${trfcs.fmt(lo, 0)} … ${trfcs.fmt(hi, 0)}`;
    }
    err.textContent = msg;
    input.classList.toggle("bad", !!msg);
    input.setAttribute("aria-invalid", msg ? "true" : "false");
    return msg ? null : Number(s);
  }
  function submitTic() {
    const values = {};
    let ok = true;
    for (const input of $$("[data-tic]")) {
      const v = validateField(input);
      if (v === null) ok = false;
      else values[input.dataset.tic] = v;
    }
    if (!ok) {
      showRefusal("TIC not sent: correct the fields marked in red");
      return false;
    }
    lastPressed = { name: "TIC", at: performance.now() };
    pendingTic = true;
    client.send({ type: "tic", values });
    return true;
  }
  let pendingTic = false;
  $("[data-form=tic]").addEventListener("submit", (e) => {
    e.preventDefault();
    submitTic();
  });
  $('[data-action="tic-fill"]').addEventListener("click", () => {
    if (!latest) return;
    for (const input of $$("[data-tic]")) {
      const ch = TIC_FROM_TELEMETRY[input.dataset.tic];
      const v = latest[ch];
      if (num(v)) input.value = String(Math.round(v * 1e4) / 1e4);
      validateField(input);
    }
  });

  // ======================================================================== failures
  const FAILURES = [
    ["guidance_frozen", "guidance frozen", "the range errors stop updating"],
    ["guidance_wild", "guidance hard-over", "the guidance commands run to a stop"],
    ["nose_sensor", "nose sensor failed", "the nose temperature sensor reads wrong"],
    ["jet_stuck_on", "jet stuck on", "a reaction jet fires continuously"],
    ["jet_failed_off", "jet failed off", "a reaction jet never fires"],
    ["elevator_stuck", "elevator stuck", "the elevator holds its present deflection"],
  ];
  function buildFailures() {
    const box = $("[data-failures]");
    box.innerHTML = "";
    for (const [name, label, hint] of FAILURES) {
      const jet = name.startsWith("jet_");
      const row = document.createElement("div");
      row.className = "fail-row";
      row.innerHTML = `<label class="chk" title="${esc(hint)}"><input type="checkbox" data-failure="${name}"> ${esc(label)}</label>` +
        (jet ? `<select data-failure-jet="${name}" aria-label="jet number">${[1, 2, 3, 4, 5, 6].map((j) => `<option>${j}</option>`).join("")}</select>` : "");
      box.appendChild(row);
      row.querySelector("input").addEventListener("change", (e) => {
        const msg = { type: "failure", name, clear: !e.target.checked };
        if (jet) msg.jet = Number(row.querySelector("select").value);
        client.send(msg);
      });
    }
  }
  function showFailures(active) {
    if (!active) return;
    const set = new Set(Array.isArray(active) ? active.map((a) => (typeof a === "string" ? a : a.name)) : Object.keys(active).filter((k) => active[k]));
    for (const cb of $$("[data-failure]")) {
      cb.checked = set.has(cb.dataset.failure);
      cb.closest(".fail-row").classList.toggle("active", cb.checked);
    }
  }

  // ============================================================ takeover, scale, scenario
  $("[data-takeover]").addEventListener("change", (e) => client.send({ type: "takeover", active: e.target.checked }));
  for (const b of $$("[data-inst-control]")) b.addEventListener("click", () => client.send({ type: "control", mode: b.dataset.instControl }));
  for (const b of $$("[data-time-scale]")) b.addEventListener("click", () => client.send({ type: "time_scale", value: Number(b.dataset.timeScale) }));
  $('[data-action="load-scenario"]').addEventListener("click", () => {
    const name = $('[data-select="scenario"]').value;
    if (name) client.send({ type: "scenario", name });
  });
  function showScenarios(list, current) {
    const sel = $('[data-select="scenario"]');
    const names = (list || []).map((s) => (typeof s === "string" ? s : s.name));
    sel.innerHTML = names.map((n) => `<option value="${esc(n)}">${esc(n)}</option>`).join("");
    if (current) sel.value = current;
  }

  // ========================================================================== charts
  const CHART_DEFAULTS = ["T_R", "Tdot_R_s", "nz_g", "alpha_deg", "bank_deg", "dr_err_nm"];
  const buf = { t: [], ch: {} };
  let lastT = null;
  const charts = [];
  function resetBuffers() {
    buf.t = [];
    buf.ch = {};
    for (const name of Object.keys(dict)) buf.ch[name] = [];
    lastT = null;
    corridorPlot && corridorPlot.clear();
    trackPlot && trackPlot.clear();
    exceedState = {};
  }
  function record(t) {
    const ts = t.t_s;
    if (!num(ts)) return;
    if (lastT !== null && ts < lastT - 1e-9) {
      resetBuffers(); // IC / a new run: simulated time went back
      clearExceedances();
    }
    if (lastT !== null && Math.abs(ts - lastT) < 1e-9) return; // HOLD / IC: no new sample
    lastT = ts;
    buf.t.push(ts);
    for (const name in buf.ch) buf.ch[name].push(num(t[name]) ? t[name] : null);
    if (buf.t.length > 40000) { // decimate by two, keeping the newest
      const keep = (a) => a.filter((_, i) => i % 2 === 1 || i === a.length - 1);
      buf.t = keep(buf.t);
      for (const name in buf.ch) buf.ch[name] = keep(buf.ch[name]);
    }
    corridorPlot.push(t.v_fps, t.h_ft);
    if (num(t.lat_deg) && num(t.lon_deg)) trackPlot.push(t.lon_deg, t.lat_deg);
    if (!hello.target) {
      const tg = trfcs.targetFrom(t.lat_deg, t.lon_deg, t.rtg_nm, t.sigma_t_deg);
      if (tg) trackPlot.target = tg;
    }
  }

  function channelOptions(selected) {
    return Object.values(dict).filter((v) => v.name !== "mode" && v.name !== "t_s")
      .map((v) => `<option value="${esc(v.name)}"${v.name === selected ? " selected" : ""}>${esc(v.name)} — ${esc(v.description)}</option>`).join("");
  }

  function makeChart(slot, channel) {
    const box = document.createElement("div");
    box.className = "chart";
    box.dataset.chart = String(slot);
    box.innerHTML = `<div class="chart-head"><select data-chart-channel="${slot}" aria-label="channel of chart ${slot + 1}">${channelOptions(channel)}</select>
      <span class="chart-val" data-chart-value="${slot}"></span></div><div class="chart-body"></div>`;
    $("[data-charts]").appendChild(box);
    const c = { slot, box, channel, plot: null };
    box.querySelector("select").addEventListener("change", (e) => {
      c.channel = e.target.value;
      buildPlot(c);
    });
    charts.push(c);
    buildPlot(c);
  }

  function buildPlot(c) {
    if (c.plot) c.plot.destroy();
    const v = dict[c.channel] || { unit: "", display_min: 0, display_max: 1 };
    const body = c.box.querySelector(".chart-body");
    const w = Math.max(200, body.clientWidth), h = Math.max(90, body.clientHeight || 118);
    const limitLines = (u) => {
      const ctx = u.ctx;
      ctx.save();
      ctx.strokeStyle = "rgba(229, 72, 58, 0.9)";
      ctx.setLineDash([6, 4]);
      ctx.lineWidth = 1.2 * devicePixelRatio;
      for (const L of [v.limit_min, v.limit_max]) {
        if (L === null || L === undefined) continue;
        const y = u.valToPos(L, "y", true);
        if (y < u.bbox.top || y > u.bbox.top + u.bbox.height) continue;
        ctx.beginPath();
        ctx.moveTo(u.bbox.left, y);
        ctx.lineTo(u.bbox.left + u.bbox.width, y);
        ctx.stroke();
      }
      ctx.restore();
    };
    const axis = { stroke: "#8f9a9a", grid: { stroke: "rgba(160,190,190,0.10)", width: 1 }, ticks: { stroke: "rgba(160,190,190,0.25)", width: 1 }, font: '11px "DejaVu Sans Mono", monospace' };
    c.plot = new uPlot({
      width: w, height: h,
      legend: { show: false },
      cursor: { drag: { x: true, y: false }, points: { show: false } },
      scales: { x: { time: false }, y: { auto: true, range: (u, lo, hi) => {
        let a = Math.min(lo, v.display_min), b = Math.max(hi, v.display_max);
        if (lo !== null && hi !== null && isFinite(lo) && isFinite(hi)) {
          // zoom in on the data when it uses little of the display range
          const span = hi - lo, disp = v.display_max - v.display_min;
          if (span < disp * 0.35) { const pad = Math.max(span * 0.2, disp * 0.02); a = lo - pad; b = hi + pad; }
          for (const L of [v.limit_min, v.limit_max]) if (L !== null && L !== undefined && Math.abs(L - (lo + hi) / 2) < disp * 0.4) { a = Math.min(a, L); b = Math.max(b, L); }
        }
        return [a, b];
      } } },
      axes: [Object.assign({ size: 24 }, axis), Object.assign({ size: 52, label: trfcs.unitText(v.unit), labelSize: 14, labelFont: '11px "DejaVu Sans", sans-serif' }, axis)],
      series: [{}, { stroke: "#ffcf73", width: 1.6, spanGaps: false }, { stroke: "#ff4b3a", width: 2.6, spanGaps: false }],
      hooks: { draw: [limitLines, (u) => trfcs.drawBranches && trfcs.drawBranches(u, c.channel)] },
    }, [[], [], []], body);
    c.v = v;
    c.dirty = true;
  }

  function updateCharts() {
    for (const c of charts) {
      const ys = buf.ch[c.channel] || [];
      const over = ys.map((y) => (trfcs.exceeded(c.v, y) ? y : null));
      // a red trace joins the sample before each exceedance so that it shows from its start
      for (let i = 1; i < over.length; i++) if (over[i] !== null && over[i - 1] === null && ys[i - 1] !== null) over[i - 1] = ys[i - 1];
      c.plot.setData([buf.t, ys, over]);
      const last = ys.length ? ys[ys.length - 1] : latest && latest[c.channel];
      const el = c.box.querySelector("[data-chart-value]");
      el.textContent = num(last) ? `${trfcs.fmt(last)} ${trfcs.unitText(c.v.unit)}` : "";
      c.box.classList.toggle("alarm", trfcs.exceeded(c.v, last));
    }
  }
  const ro = new ResizeObserver(() => {
    for (const c of charts) {
      const body = c.box.querySelector(".chart-body");
      if (c.plot && body.clientWidth > 50) c.plot.setSize({ width: body.clientWidth, height: Math.max(90, body.clientHeight) });
    }
  });
  ro.observe($("[data-charts]"));

  // ====================================================================== exceedances
  let exceedState = {};
  const exList = $('[data-list="exceedances"]');
  function clearExceedances() {
    exList.innerHTML = '<li class="empty">none</li>';
    exceedState = {};
  }
  function checkExceedances(t) {
    for (const name in dict) {
      const v = dict[name];
      if (v.limit_min == null && v.limit_max == null) continue;
      const x = t[name];
      if (!num(x)) continue;
      const over = trfcs.exceeded(v, x);
      const st = exceedState[name];
      if (over && !st) {
        const li = document.createElement("li");
        li.dataset.channel = name;
        li.className = "active";
        const bound = v.limit_max != null && x > v.limit_max ? `> ${trfcs.fmt(v.limit_max)}` : `< ${trfcs.fmt(v.limit_min)}`;
        li.innerHTML = `<span class="ex-t">t = ${trfcs.fmtTime(t.t_s)} s</span> <b>${esc(name)}</b> ${bound} ${esc(trfcs.unitText(v.unit))}
          <span class="ex-peak">peak <i>${trfcs.fmt(x)}</i></span><span class="ex-end"></span>`;
        li.title = v.description;
        const empty = exList.querySelector(".empty");
        if (empty) empty.remove();
        exList.prepend(li);
        exceedState[name] = { li, peak: x, upper: v.limit_max != null && x > v.limit_max };
      } else if (over && st) {
        if (st.upper ? x > st.peak : x < st.peak) {
          st.peak = x;
          st.li.querySelector(".ex-peak i").textContent = trfcs.fmt(x);
        }
      } else if (!over && st) {
        st.li.classList.remove("active");
        st.li.querySelector(".ex-end").textContent = ` until ${trfcs.fmtTime(t.t_s)} s`;
        delete exceedState[name];
      }
    }
  }

  // ======================================================================= the teletype
  const tty = $('[data-log="printout"]');
  client.on("printout", (p) => {
    const atEnd = tty.scrollTop + tty.clientHeight >= tty.scrollHeight - 4;
    let text = String(p.text || "");
    if (!text.endsWith("\n")) text += "\n";
    tty.append(document.createTextNode(text));
    if (tty.textContent.length > 400000) tty.textContent = tty.textContent.slice(-300000);
    if (atEnd) tty.scrollTop = tty.scrollHeight;
    const l = $('[data-lamp="DUMP"]');
    l.classList.add("on");
    clearTimeout(l._t);
    l._t = setTimeout(() => l.classList.remove("on"), 1200);
  });
  $('[data-action="copy-log"]').addEventListener("click", async () => {
    const note = $("[data-copy-note]");
    try {
      await navigator.clipboard.writeText(tty.textContent);
      note.textContent = "copied";
    } catch (e) {
      const r = document.createRange();
      r.selectNodeContents(tty);
      const s = getSelection();
      s.removeAllRanges();
      s.addRange(r);
      note.textContent = "selected: press Ctrl+C";
    }
    setTimeout(() => (note.textContent = ""), 2500);
  });
  $('[data-action="clear-log"]').addEventListener("click", () => (tty.textContent = ""));

  // ======================================================================== status etc.
  function showPacing(s) {
    const dl = $("[data-pacing]");
    const p = s.pacing || s.stats || {};
    const rows = [];
    const ms = (x) => (num(x) ? `${x.toFixed(2)} ms` : "—");
    const pick = (...keys) => keys.map((k) => p[k]).find((x) => x !== undefined);
    rows.push(["lateness p50", ms(pick("p50_ms", "lateness_p50_ms", "p50"))]);
    rows.push(["lateness p99", ms(pick("p99_ms", "lateness_p99_ms", "p99"))]);
    rows.push(["lateness max", ms(pick("max_ms", "lateness_max_ms", "max"))]);
    const ov = pick("overruns", "overrun_count");
    rows.push(["overruns", ov === undefined ? "—" : String(ov)]);
    rows.push(["drift", ms(pick("drift_ms", "drift"))]);
    for (const [k, val] of Object.entries(p)) {
      if (/p50|p99|max|overrun|drift/.test(k)) continue;
      if (!/compute_p99|publish_hz|late_slices|reanchors|slip/.test(k)) continue;
      if (typeof val === "number" || (typeof val === "string" && val.length < 24)) rows.push([k.replace(/_/g, " "), typeof val === "number" ? trfcs.fmt(val) : val]);
    }
    dl.innerHTML = rows.map(([k, val]) => `<dt>${esc(k)}</dt><dd>${esc(val)}</dd>`).join("");
    const cl = $('[data-list="clients"]');
    const clients = s.clients || [];
    const roles = Array.isArray(clients) ? clients : Object.entries(clients).map(([role, n]) => ({ role, n }));
    cl.innerHTML = roles.length ? roles.map((c) => {
      const role = typeof c === "string" ? c : c.role;
      const n = typeof c === "object" && c.n !== undefined ? ` × ${c.n}` : "";
      const who = typeof c === "object" && (c.addr || c.peer || c.id) ? ` <small>${esc(c.addr || c.peer || c.id)}</small>` : "";
      return `<li data-role="${esc(role)}"><span class="role">${esc(role)}</span>${esc(n)}${who}</li>`;
    }).join("") : '<li class="empty">no clients</li>';
  }

  let hello = {};
  client.on("hello", (h) => {
    hello = h;
    const fresh = JSON.stringify(Object.keys(trfcs.dictionary(h))) !== JSON.stringify(Object.keys(dict));
    dict = trfcs.dictionary(h);
    if (fresh) {
      resetBuffers();
      $("[data-charts]").innerHTML = "";
      charts.length = 0;
      CHART_DEFAULTS.filter((n) => dict[n]).forEach((n, i) => makeChart(i, n));
    }
    const lim = (n, k, d) => (dict[n] && dict[n][k] != null ? dict[n][k] : d);
    const limits = { t: lim("T_R", "limit_max", 3200), nz: lim("nz_g", "limit_max", 3), q: lim("qbar_psf", "limit_max", 400) };
    if (JSON.stringify(limits) !== JSON.stringify(corridorLimits)) {
      corridorLimits = limits;
      corridorPlot.rebuild(limits);
      setCorridorLegend(limits);
    }
    if (h.tic && Array.isArray(h.tic.fields)) buildTic(h.tic.fields.map((f) => [f.key, f.label || f.key, f.unit || "", f.min, f.max, f.value ?? ""]));
    if (h.scenarios) showScenarios(h.scenarios, h.scenario || (h.session && h.session.scenario));
    const sess = h.session || {};
    const target = h.target || sess.target;
    if (target && num(target.latitude_deg)) {
      trackPlot.target = [target.latitude_deg, target.longitude_deg];
      hello.target = target;
    }
    if (sess.initial) {
      for (const input of $$("[data-tic]")) {
        const v = sess.initial[input.dataset.tic];
        if (num(v)) { input.value = String(v); validateField(input); }
      }
    }
    if (h.status) onStatus(h.status);
    $('[data-readout="role"]').textContent = h.role || "";
    if (h.mode) setMode(h.mode);
    if (h.legal_buttons) setLegal(h.legal_buttons);
    client.send({ type: "recordings" });
  });

  client.on("telemetry", (t) => {
    latest = t;
    trfcs.telemetryCount += 1;
    record(t);
    checkExceedances(t);
    if (!pending) {
      pending = true;
      requestAnimationFrame(frame);
    }
  });

  let lastChart = 0;
  function frame() {
    pending = false;
    if (!latest) return;
    trfcs.timed(() => {
      const t = latest;
      $('[data-readout="t_s"]').textContent = trfcs.fmtTime(t.t_s);
      setMode(t.mode);
      const now = performance.now();
      if (now - lastChart > 100) { // charts and X-Y plots at 10 Hz
        lastChart = now;
        updateCharts();
        trackPlot.fit();
        corridorPlot.render();
        trackPlot.render();
      }
    });
  }

  client.on("status", onStatus);
  function onStatus(s) {
    if (s.error) return showRefusal(s.error);
    setMode(s.mode);
    setLegal(s.legal_buttons || s.legal);
    setTimeScale(s.time_scale);
    if (s.control) $('[data-readout="control"]').textContent = String(s.control).toUpperCase();
    if (s.takeover !== undefined) $("[data-takeover]").checked = !!s.takeover;
    for (const b of $$("[data-inst-control]")) b.classList.toggle("active", b.dataset.instControl === s.control);
    if (s.failures) showFailures(s.failures);
    const rec = s.recording;
    $("[data-recording]").textContent = rec ? `recording: ${typeof rec === "string" ? rec : rec.run || rec.name || "on"}` : "";
    if (s.footprint) trackPlot.footprint = s.footprint;
    const rp = s.replay;
    $("[data-replay-state]").textContent = rp ? `replaying ${rp.run} at ${rp.time_scale}× · entry ${rp.entry}/${rp.entries}` +
      (rp.paused ? " · paused" : "") + (rp.dumps_verified ? ` · ${rp.dumps_verified} DUMPs verified` : "") +
      (rp.finished ? " · finished" : "") + (rp.problem ? ` · ${rp.problem}` : "") : "";
    const pauseBtn = $('[data-action="replay-pause"]');
    pauseBtn.disabled = !rp || rp.finished;
    pauseBtn.textContent = rp && rp.paused ? "resume" : "pause";
    pauseBtn.setAttribute("aria-pressed", rp && rp.paused ? "true" : "false");
    $('[data-form="replay-seek"] button').disabled = !rp;
    if (s.scenario) $("[data-readout=scenario]").textContent = s.scenario;
    showPacing(s);
  }
  client.on("ack", (a) => {
    if (a.of === "tic") {
      pendingTic = false;
      for (const el of $$("[data-field-error]")) el.textContent = "";
      for (const input of $$("[data-tic]")) { input.classList.remove("bad"); input.setAttribute("aria-invalid", "false"); }
      showRefusal("TIC accepted: the machine is at the new initial conditions", "ok");
    }
  });
  client.on("takeover", (m) => ($("[data-takeover]").checked = !!m.active));
  client.on("fault", (f) => showRefusal(`core fault: ${f.message || f.reason || JSON.stringify(f)}`));
  client.on("footprint", (f) => {
    // the predictor feed (docs/protocol.md): points [{bank_deg, lat_deg, lon_deg, ...}] in bank
    // order (an open fan), current {lat_deg, lon_deg}; [[lat, lon], ...] is taken as a polygon
    const pts = f.points || f.footprint || [];
    const objects = pts.length && !Array.isArray(pts[0]);
    trackPlot.footprint = objects ? pts.filter((q) => isFinite(q.lat_deg) && isFinite(q.lon_deg)).map((q) => [q.lat_deg, q.lon_deg]) : pts;
    trackPlot.footprintOpen = objects;
    const cur = f.current;
    trackPlot.predicted = cur && isFinite(cur.lat_deg) && isFinite(cur.lon_deg) ? [cur.lat_deg, cur.lon_deg] : null;
    trackPlot.dirty = true;
  });

  client.on("error", (e) => {
    const fields = e.fields || {};
    const keys = Object.keys(fields);
    if (keys.length || pendingTic) {
      for (const el of $$("[data-field-error]")) if (!keys.length) el.textContent = el.textContent;
      for (const k of keys) {
        const key = k.replace(/^initial\./, "").replace(/^tic\./, "");
        const el = $(`[data-field-error="${key}"]`);
        if (el) {
          el.textContent = fields[k];
          const input = $(`[data-tic="${key}"]`);
          if (input) { input.classList.add("bad"); input.setAttribute("aria-invalid", "true"); }
        }
      }
    }
    pendingTic = false;
    showRefusal(e.reason || "refused");
  });

  client.on("recordings", (r) => {
    const ul = $('[data-list="recordings"]');
    const runs = r.tree || r.runs || r.recordings || r.items || [];
    if (!runs.length) {
      ul.innerHTML = '<li class="empty">no recordings yet</li>';
      return;
    }
    ul.innerHTML = "";
    // the recordings as a tree: each run followed by its branches (forks), indented one step per
    // generation (one item per run, so an item's text is its own run's)
    const add = (parentUl, run, depth = 0) => {
      const id = typeof run === "string" ? run : run.run || run.name || run.id;
      const when = typeof run === "object" ? run.created_utc || (num(run.mtime) ? new Date(run.mtime * 1000).toISOString() : "") : "";
      const fork = typeof run === "object" && run.parent ? `branch at ${trfcs.fmt(run.fork_t_s, 1)} s` : "";
      const meta = typeof run === "object" ? [run.scenario, fork, String(when).replace("T", " ").slice(0, 19), num(run.journal_bytes) ? `${Math.round(run.journal_bytes / 1024)} kB journal` : ""].filter(Boolean).join(" · ") : "";
      const li = document.createElement("li");
      li.dataset.run = id;
      li.dataset.depth = String(depth);
      if (run.parent) li.dataset.parent = run.parent;
      li.style.setProperty("--depth", String(depth));
      li.innerHTML = `<div class="rec-name">${depth ? "↳ " : ""}${esc(id)}</div><div class="rec-meta">${esc(meta)}</div>
        <div class="rec-act"><button type="button" class="btn small" data-replay="1">replay 1×</button><button type="button" class="btn small" data-replay="20">20×</button>
        <a class="btn small" data-debrief-run href="/debrief?run=${encodeURIComponent(id)}&token=${encodeURIComponent(client.token)}" target="_blank" rel="noopener">debrief</a></div>`;
      for (const b of li.querySelectorAll("[data-replay]")) b.addEventListener("click", () => client.send({ type: "replay", run: id, time_scale: Number(b.dataset.replay) }));
      parentUl.appendChild(li);
      for (const ch of run.children || []) add(parentUl, ch, depth + 1);
    };
    for (const run of runs) add(ul, run);
  });
  $('[data-action="list-recordings"]').addEventListener("click", () => client.send({ type: "recordings" }));
  $('[data-action="replay-stop"]').addEventListener("click", () => client.send({ type: "replay", stop: true }));
  $('[data-action="replay-pause"]').addEventListener("click", (ev) =>
    client.send({ type: "replay", pause: ev.currentTarget.getAttribute("aria-pressed") !== "true" }));
  $('[data-form="replay-seek"]').addEventListener("submit", (ev) => {
    ev.preventDefault();
    const v = Number(ev.currentTarget.elements.seek_s.value);
    if (Number.isFinite(v) && v >= 0) client.send({ type: "replay", seek_s: v });
  });

  // ================================================================ start
  let corridorLimits = { t: 3200, nz: 3, q: 400 };
  const corridorPlot = trfcs.corridorPlot($('[data-plot="corridor"]'), corridorLimits);
  const trackPlot = trfcs.trackPlot($('[data-plot="track"]'));
  trfcs.plots = { corridorPlot, trackPlot };
  // for web/js/branches.js: the live buffers (refilled after a rewind) and a redraw of every plot
  trfcs.instructor = { buf, charts, resetBuffers, record, redraw() {
    for (const c of charts) c.plot.redraw();
    corridorPlot.dirty = trackPlot.dirty = true;
    corridorPlot.render();
    trackPlot.render();
  } };
  function setCorridorLegend(l) {
    $('[data-legend="corridor"]').innerHTML =
    `<span class="lg" style="--c:#e5483a">temperature (T ${l.t} °R) and load (${l.nz} g, ${l.q} lb/ft²) limits</span>` +
    '<span class="lg" style="--c:#6cc2ff">recovery ceiling</span><span class="lg dash" style="--c:#9ee6b0">equilibrium glide</span>' +
    '<span class="lg" style="--c:#ffcf73">flight</span>';
  }
  setCorridorLegend(corridorLimits);
  $('[data-legend="track"]').innerHTML = '<span class="lg" style="--c:#ffcf73">ground track</span><span class="lg" style="--c:#ff6b5a">target</span><span class="lg" style="--c:#6cc2ff">predicted footprint (banks −75…75°, α on the TRFCS program, held in fixed mode; ◆ present controls)</span>';
  corridorPlot.render();
  trackPlot.render();
  buildTic(TIC_FIELDS);
  buildFailures();
  setTimeScale(1);
  client.connect();
})();
