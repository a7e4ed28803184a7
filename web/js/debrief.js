// The debrief page (/debrief?run=RUN&token=TOKEN): the branches of the flight RUN belongs to,
// compared in a table (GET /api/debrief) with their time histories overlaid (each branch's
// telemetry.csv), the channels the instructor picks.
"use strict";

(function () {
  const $ = (s, r = document) => r.querySelector(s);
  const esc = (s) => String(s).replace(/[&<>"]/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;" })[c]);
  const q = new URLSearchParams(location.search);
  const run = q.get("run") || "", token = q.get("token") || "";
  const COLORS = ["#ffcf73", "#6cc2ff", "#9ee6b0", "#ff8a7a", "#d7a6ff", "#f4f1e4", "#ffa94d", "#74c0fc"];
  const DEFAULT_CHANNELS = ["h_ft", "Ts_R", "nz_g", "qbar_psf"];
  $("[data-link=console]").href = `/instructor?token=${encodeURIComponent(token)}`;
  const tel = {}; // run -> {t: [], ch: {name: []}}
  let branches = [];
  const shown = new Set();

  function fail(text) {
    const el = $("[data-refusal]");
    el.textContent = text;
    el.classList.add("show");
  }
  const fmt = (x, d) => (typeof x === "number" && isFinite(x) ? x.toFixed(d) : "–");
  const peak = (r, n, d) => (r.peaks && r.peaks[n] ? `${fmt(r.peaks[n].value, d)} (${fmt(r.peaks[n].t_s, 0)})` : "–");

  function renderTable() {
    const body = $("[data-debrief-table] tbody");
    body.innerHTML = "";
    branches.forEach((r, i) => {
      const tr = document.createElement("tr");
      tr.dataset.branchRow = r.run;
      const color = COLORS[i % COLORS.length];
      if (r.problem) {
        tr.innerHTML = `<td></td><td>${esc(r.run)}</td><td>${esc(r.parent || "(root)")}</td><td colspan="10">${esc(r.problem)}</td>`;
      } else {
        const past = Object.entries(r.time_past_limit_s || {}).filter(([, v]) => v > 0).map(([k, v]) => `${k} ${fmt(v, 0)}`).join(", ") || "0";
        const inputs = (r.pilot_inputs || []).map((p) => `${p.name} ${p.value} @ ${fmt(p.t_s, 1)} s`).join("; ");
        tr.innerHTML = `<td><input type="checkbox" data-show-branch="${esc(r.run)}" ${shown.has(r.run) ? "checked" : ""} aria-label="show ${esc(r.run)}"></td>
          <td><span class="swatch" style="background:${color}"></span>${esc(r.run)}</td>
          <td>${r.parent ? `${esc(r.parent)} @ ${fmt(r.fork_t_s, 1)} s` : "(root)"}</td><td>${fmt(r.end_t_s, 0)}</td>
          <td>${peak(r, "Ts_R", 0)}</td><td>${peak(r, "T_R", 0)}</td><td>${peak(r, "nz_g", 2)}</td><td>${peak(r, "qbar_psf", 0)}</td>
          <td>${esc(past)}</td><td data-cell="miss">${fmt(r.miss.miss_nm, 1)}</td><td>${fmt(r.propellant.used_slug, 3)}</td>
          <td title="${esc(inputs)}">${(r.pilot_inputs || []).length}</td><td data-cell="score">${fmt(r.score, 2)}</td>`;
      }
      body.appendChild(tr);
    });
    for (const cb of body.querySelectorAll("[data-show-branch]")) cb.addEventListener("change", () => {
      if (cb.checked) shown.add(cb.dataset.showBranch); else shown.delete(cb.dataset.showBranch);
      renderCharts();
    });
  }

  function parseCsv(text) {
    const ch = window.trfcs.parseTelemetryCsv(text);
    return { t: ch.t_s, ch, names: Object.keys(ch).filter((h) => h !== "t_s" && h !== "mode") };
  }

  const charts = [];
  function renderCharts() {
    for (const c of charts) c.destroy();
    charts.length = 0;
    const box = $("[data-debrief-charts]");
    box.innerHTML = "";
    const picked = Array.from($("[data-debrief-channels]").selectedOptions).map((o) => o.value);
    const runs = branches.filter((r) => shown.has(r.run) && tel[r.run]);
    for (const name of picked) {
      const div = document.createElement("div");
      div.className = "debrief-chart";
      div.dataset.debriefChart = name;
      div.innerHTML = `<div class="chart-head">${esc(name)}</div>`;
      box.appendChild(div);
      if (!runs.length) continue;
      const data = uPlot.join(runs.map((r) => [tel[r.run].t, tel[r.run].ch[name]]));
      const series = [{}].concat(runs.map((r) => ({ label: r.run, stroke: COLORS[branches.indexOf(r) % COLORS.length], width: 1.6 })));
      charts.push(new uPlot({ width: Math.max(300, box.clientWidth - 20), height: 170, scales: { x: { time: false } },
        series, legend: { show: true } }, data, div));
    }
  }

  async function load() {
    if (!run) return fail("no run given: open this page from the instructor's console (?run=...)");
    const r = await fetch(`/api/debrief?run=${encodeURIComponent(run)}&token=${encodeURIComponent(token)}`);
    if (!r.ok) return fail(`debrief of ${run}: ${r.status} ${(await r.text()).slice(0, 200)}`);
    const d = await r.json();
    branches = d.branches || [];
    $("[data-debrief-root]").textContent = d.root || run;
    $("[data-debrief-root-name]").textContent = d.root || run;
    $("[data-score-formula]").textContent = d.score_formula || "";
    for (const b of branches) shown.add(b.run);
    renderTable();
    await Promise.all(branches.filter((b) => !b.problem).map(async (b) => {
      const t = await fetch(`/api/runs/${encodeURIComponent(b.run)}/telemetry.csv?token=${encodeURIComponent(token)}`);
      if (t.ok) tel[b.run] = parseCsv(await t.text());
    }));
    const any = Object.values(tel)[0];
    const sel = $("[data-debrief-channels]");
    sel.innerHTML = (any ? any.names : DEFAULT_CHANNELS).map((n) => `<option value="${esc(n)}"${DEFAULT_CHANNELS.includes(n) ? " selected" : ""}>${esc(n)}</option>`).join("");
    sel.addEventListener("change", renderCharts);
    renderCharts();
    document.body.dataset.loaded = "true";
  }
  load().catch((e) => fail(`debrief: ${e}`));
})();
