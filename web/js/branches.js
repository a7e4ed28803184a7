// The instructor's rewind and the session's branches (docs/protocol.md: rewind, takeover_replay,
// status.branch / status.rewinding): a timeline of the flight's simulated time with its DUMPs,
// inputs and forks marked (click it, or type a time, to rewind there); the branches of this
// flight drawn faded behind the live one in the strip charts, the h-V corridor and the ground
// track, each labelled and selectable; the link to the debrief page.
"use strict";

(function () {
  const trfcs = window.trfcs;
  const client = trfcs.client;
  const $ = (s, r = document) => r.querySelector(s);
  const esc = (s) => String(s).replace(/[&<>"]/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;" })[c]);
  const COLORS = ["#6cc2ff", "#9ee6b0", "#ff8a7a", "#d7a6ff", "#f4f1e4", "#ffa94d"];
  const token = () => encodeURIComponent(client.token || "");
  const timeline = $("[data-timeline]");
  let status = {};
  let spanEnd = 0; // the flown span's end, s
  let marks = []; // {t_s, kind}
  let journalRun = null, journalAt = 0;
  const overlays = new Map(); // run -> {run, label, color, t, ch, shown}
  let family = null; // the runs of this flight (its tree)
  // a message with an id, answered by the ack or error carrying it back
  const waiting = new Map();
  let nextId = 1;
  function request(msg, timeoutMs = 60000) {
    const id = `branches-${nextId++}`;
    return new Promise((resolve) => {
      if (!client.send(Object.assign({ id }, msg))) return resolve({ type: "error", reason: "not connected" });
      const timer = setTimeout(() => { waiting.delete(id); resolve({ type: "error", reason: "no answer" }); }, timeoutMs);
      waiting.set(id, (m) => { clearTimeout(timer); resolve(m); });
    });
  }
  for (const kind of ["ack", "error"]) client.on(kind, (m) => {
    const fn = m.id !== undefined && waiting.get(m.id);
    if (fn) { waiting.delete(m.id); fn(m); }
  });

  // ------------------------------------------------------------------------------ timeline
  function drawTimeline() {
    const w = timeline.clientWidth || 1;
    const end = Math.max(spanEnd, 1e-9);
    for (const el of timeline.querySelectorAll(".mark")) el.remove();
    for (const m of marks) {
      if (m.t_s > end) continue;
      const el = document.createElement("div");
      el.className = "mark";
      el.dataset.timelineMark = m.kind;
      el.dataset.t = String(m.t_s);
      el.title = `${m.kind} at ${m.t_s.toFixed(1)} s`;
      el.style.left = `${(100 * m.t_s) / end}%`;
      timeline.appendChild(el);
    }
    const now = status.t_s || 0;
    timeline.querySelector(".flown").style.width = `${Math.min(100, (100 * spanEnd) / end)}%`;
    timeline.querySelector(".now").style.left = `${Math.min(100, (100 * now) / end)}%`;
    timeline.dataset.spanEnd = String(spanEnd);
    timeline.setAttribute("aria-valuemin", "0");
    timeline.setAttribute("aria-valuemax", String(spanEnd));
    timeline.setAttribute("aria-valuenow", String(now));
    void w;
  }
  timeline.addEventListener("click", (ev) => {
    if (!spanEnd) return;
    const r = timeline.getBoundingClientRect();
    let t = ((ev.clientX - r.left) / r.width) * spanEnd;
    const near = marks.filter((m) => Math.abs(m.t_s - t) / spanEnd * r.width < 5); // snap to a mark within 5 px
    if (near.length) t = near[0].t_s;
    rewind(Math.max(0, Math.min(spanEnd, t)));
  });
  $("[data-form=rewind]").addEventListener("submit", (ev) => {
    ev.preventDefault();
    const v = Number(ev.currentTarget.elements.t_s.value);
    if (Number.isFinite(v)) rewind(v);
  });
  $("[data-action=takeover-replay]").addEventListener("click", async () => {
    const r = await request({ type: "takeover_replay" });
    afterFork(r);
  });
  async function rewind(t) {
    $("[data-rewinding]").textContent = `rewinding to ${t.toFixed(1)} s…`;
    const r = await request({ type: "rewind", t_s: t });
    afterFork(r);
  }
  async function afterFork(r) {
    if (!r || r.type !== "ack") {
      $("[data-rewinding]").textContent = r ? `refused: ${r.reason}` : "";
      return;
    }
    const res = r.result || {};
    $("[data-rewinding]").textContent = `standing in ${res.mode} at ${Number(res.t_s).toFixed(1)} s (${(1000 * (res.wall_s || 0)).toFixed(0)} ms, ` +
      `${res.dumps_verified || 0} DUMPs verified on the way)`;
    await refillLive();
    client.send({ type: "recordings" });
  }
  // the live buffers from the start again (a rewind sent simulated time back: the charts reset)
  async function refillLive() {
    const ins = trfcs.instructor;
    const r = await fetch("/api/history");
    if (!r.ok) return;
    const h = await r.json();
    ins.resetBuffers();
    const cols = h.columns, n = h.rows;
    for (let i = 0; i < n; i++) {
      const row = {};
      for (const k of h.channels) row[k] = cols[k][i];
      ins.record(row);
    }
    ins.redraw();
  }

  // ------------------------------------------------------------------------------ journal marks
  async function loadMarks(run) {
    const r = await fetch(`/api/runs/${encodeURIComponent(run)}/journal.jsonl?token=${token()}`);
    if (!r.ok) return;
    const lines = (await r.text()).split("\n").filter(Boolean);
    let start = 0;
    const entries = [];
    for (const line of lines.slice(1)) {
      try { entries.push(JSON.parse(line)); } catch (e) { break; }
    }
    entries.forEach((e, i) => { if (e.type === "button" && (e.button === "IC" || e.button === "TIC")) start = i + 1; });
    marks = [];
    for (const e of entries.slice(start)) {
      if (e.type === "dump") marks.push({ t_s: e.t_s, kind: "dump" });
      else if (e.type === "fork") marks.push({ t_s: e.t_s, kind: "fork" });
      else if (["input", "control", "failure"].includes(e.type) || (e.type === "button" && e.mode_before !== e.mode_after)) marks.push({ t_s: e.t_s, kind: "event" });
    }
    drawTimeline();
  }

  // ------------------------------------------------------------------------------ overlays
  trfcs.drawBranches = function (u, channel) {
    const ctx = u.ctx;
    ctx.save();
    ctx.beginPath();
    ctx.rect(u.bbox.left, u.bbox.top, u.bbox.width, u.bbox.height);
    ctx.clip();
    for (const o of overlays.values()) {
      if (!o.shown || !o.ch[channel]) continue;
      ctx.strokeStyle = o.color;
      ctx.globalAlpha = 0.45;
      ctx.lineWidth = 1.2 * devicePixelRatio;
      ctx.beginPath();
      let started = false;
      o.t.forEach((t, i) => {
        const y = o.ch[channel][i];
        if (!Number.isFinite(y)) return;
        const X = u.valToPos(t, "x", true), Y = u.valToPos(y, "y", true);
        if (started) ctx.lineTo(X, Y); else { ctx.moveTo(X, Y); started = true; }
      });
      ctx.stroke();
    }
    ctx.restore();
  };
  function applyXY() {
    const shown = [...overlays.values()].filter((o) => o.shown);
    trfcs.plots.corridorPlot.branches = shown.map((o) => ({ label: o.label, color: o.color, pts: o.t.map((_, i) => [o.ch.v_fps[i], o.ch.h_ft[i]]) }));
    trfcs.plots.trackPlot.branches = shown.map((o) => ({ label: o.label, color: o.color, pts: o.t.map((_, i) => [o.ch.lon_deg[i], o.ch.lat_deg[i]]) }));
    trfcs.instructor.redraw();
  }
  function listBranches() {
    const ul = $("[data-list=branches]");
    const current = (status.branch && status.branch.id) || (status.recording && status.recording.run);
    ul.innerHTML = "";
    const cur = document.createElement("li");
    cur.dataset.branchItem = current || "live";
    cur.innerHTML = `<span class="swatch" style="background:#ffcf73"></span><b>${esc(current || "live")}</b> (flying now, bright)`;
    ul.appendChild(cur);
    for (const o of overlays.values()) {
      const li = document.createElement("li");
      li.dataset.branchItem = o.run;
      li.innerHTML = `<label><input type="checkbox" data-branch-toggle="${esc(o.run)}" ${o.shown ? "checked" : ""}>
        <span class="swatch" style="background:${o.color}"></span>${esc(o.label)}</label>`;
      li.querySelector("input").addEventListener("change", (ev) => { o.shown = ev.target.checked; applyXY(); });
      ul.appendChild(li);
    }
  }
  // this flight's family in the recordings' tree: the tree holding the present run or its parent
  function findFamily(tree, names) {
    const has = (n) => names.includes(n.run) || (n.children || []).some(has);
    return tree.find(has) || null;
  }
  client.on("recordings", async (r) => {
    const b = status.branch || {};
    const names = [b.id, b.parent, ...(b.lineage || []), status.recording && status.recording.run].filter(Boolean);
    family = findFamily(r.tree || [], names);
    const current = b.id || (status.recording && status.recording.run);
    const members = [];
    const walk = (n) => { members.push(n); (n.children || []).forEach(walk); };
    if (family) walk(family);
    let k = overlays.size;
    for (const m of members) {
      if (m.run === current || overlays.has(m.run) || !(m.files || []).includes("telemetry.csv")) continue;
      const t = await fetch(`/api/runs/${encodeURIComponent(m.run)}/telemetry.csv?token=${token()}`);
      if (!t.ok) continue;
      const ch = trfcs.parseTelemetryCsv(await t.text());
      overlays.set(m.run, { run: m.run, label: m.parent ? `${m.run} (fork ${Number(m.fork_t_s).toFixed(0)} s)` : `${m.run} (first flight)`,
        color: COLORS[k++ % COLORS.length], t: ch.t_s, ch, shown: true });
    }
    listBranches();
    applyXY();
  });

  // ------------------------------------------------------------------------------ status
  client.on("status", (s) => {
    if (s.error) return;
    status = s;
    const rw = s.rewinding;
    if (rw) $("[data-rewinding]").textContent = `rewinding to ${Number(rw.t_s).toFixed(1)} s: ${Math.round(100 * rw.progress)} %`;
    const b = s.branch;
    $("[data-branch]").textContent = b ? `branch ${b.id || "(unrecorded)"} of ${b.parent} at ${Number(b.fork_t_s).toFixed(1)} s` +
      (b.recording ? " · recording" : " · standing at the fork: OP flies it out") : "first flight (no branch yet)";
    $("[data-branch]").dataset.parent = b ? b.parent || "" : "";
    const run = (s.recording && s.recording.run) || (b && b.parent);
    const debrief = (b && b.lineage && b.lineage[0]) || run;
    if (debrief) $("[data-link=debrief]").href = `/debrief?run=${encodeURIComponent(debrief)}&token=${token()}`;
    if (s.replay) { spanEnd = Math.max(spanEnd, s.t_s || 0); }
    else spanEnd = Math.max(s.t_s || 0, b && !b.recording ? spanEnd : 0);
    const now = performance.now();
    if (run && (run !== journalRun || now - journalAt > 3000)) {
      journalRun = run;
      journalAt = now;
      loadMarks(run);
    }
    drawTimeline();
  });
  client.on("hello", () => client.send({ type: "recordings" }));
})();
