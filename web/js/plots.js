// X-Y plots of the instructor's console (canvas): altitude against velocity over the entry
// corridor (seed 001, Figure 5), and the ground track with the target.
//
// The corridor is computed here, once, from stated assumptions (docs/cockpit.md):
//   vehicle  W = 203,000 lb, S = 2690 ft^2 (assets/vehicles/trfcs_glider.toml), hypersonic
//            C_L(40 deg) = 0.963, C_D(40 deg) = 0.760 (its fg2 tables) for the load and
//            recovery lines; C_N = C_L cos a + C_D sin a.
//   density  U.S. Standard Atmosphere 1962, every 10,000 ft (assets/atmosphere/us1962.csv),
//            log-linear between nodes.
//   equilibrium glide (seed eq. 3)  q S C_L = W (1 - V^2 / Vc^2), Vc^2 = GM / (R_E + h),
//            drawn for C_L = 0.4 and C_L = 0.9.
//   temperature limit  the nose sensor's radiation-equilibrium temperature (T_R, the
//            "temperature" meter) at its dictionary limit, at alpha = 40 deg:
//            eps sigma T^4 = cos^1.5(a) 17,856 sqrt(rho / R_n) (V / 1e4)^3 with eps = 0.8,
//            R_n = 1 ft (sim_core/digital/heating.py; seed eqs. 27-32).
//   load limits  nz = q S C_N / W at the nz_g limit; q at the qbar_psf limit.
//   recovery ceiling  the highest altitude from which a wings-level entry at alpha = 40 deg
//            started with h-dot = 0 pulls out (first minimum of altitude, or 400 s of flight) with nz,
//            q and Ts inside their limits: a 2-D point-mass integration over a spherical Earth, bisected in h.
"use strict";

(function () {
  const trfcs = (window.trfcs = window.trfcs || {});

  const RHO = [2.3769e-03, 1.7555e-03, 1.2673e-03, 8.9069e-04, 5.8728e-04, 3.6392e-04, 2.2561e-04, 1.3920e-04,
    8.5710e-05, 5.3147e-05, 3.3182e-05, 2.0659e-05, 1.2901e-05, 8.1907e-06, 5.2818e-06, 3.4558e-06, 2.3222e-06,
    1.5901e-06, 1.1058e-06, 7.6654e-07, 5.2704e-07, 3.6514e-07, 2.4975e-07, 1.6749e-07, 1.0988e-07, 7.0340e-08,
    4.3803e-08, 2.5400e-08, 1.4487e-08, 8.2669e-09, 4.6241e-09, 2.5839e-09, 1.4837e-09, 8.6889e-10, 5.1394e-10,
    3.1459e-10, 1.9845e-10, 1.2342e-10, 8.0155e-11, 5.4164e-11, 3.6163e-11, 2.4834e-11, 1.7875e-11, 1.3346e-11,
    1.0260e-11, 8.0796e-12, 6.4908e-12, 5.3034e-12, 4.3966e-12, 3.6909e-12, 3.1690e-12];
  const LNRHO = RHO.map(Math.log);
  const DH = 10000;
  const W = 203000, S = 2690, GM = 1.4076443e16, RE = 20925646, G0 = 32.174;
  const CL40 = 0.963, CD40 = 0.760, A40 = 40 * Math.PI / 180;
  const CN40 = CL40 * Math.cos(A40) + CD40 * Math.sin(A40);
  const EPS_SIGMA = 0.8 * 4.7564e-13, SG = 17856, RN = 1.0;

  function rho(h) {
    const x = Math.max(0, Math.min(h, DH * (RHO.length - 1) - 1)) / DH;
    const i = Math.floor(x);
    return Math.exp(LNRHO[i] + (LNRHO[i + 1] - LNRHO[i]) * (x - i));
  }
  function altitudeOf(r) {
    // inverse of rho(h) on the table (rho falls monotonically)
    if (!(r > 0)) return null;
    const lr = Math.log(r);
    if (lr >= LNRHO[0]) return 0;
    for (let i = 0; i < LNRHO.length - 1; i++) {
      if (lr <= LNRHO[i] && lr >= LNRHO[i + 1]) return DH * (i + (lr - LNRHO[i]) / (LNRHO[i + 1] - LNRHO[i]));
    }
    return null;
  }
  function eqGlide(V, cl) {
    let h = 200000;
    for (let k = 0; k < 4; k++) {
      const vc2 = GM / (RE + h);
      const f = 1 - (V * V) / vc2;
      if (f <= 0) return null;
      h = altitudeOf((2 * W * f) / (S * cl * V * V));
      if (h === null) return null;
    }
    return h;
  }
  // the nose sensor's temperature at alpha = 40 deg: the convective stagnation rate times cos^1.5 alpha
  const COS15 = Math.pow(Math.cos(A40), 1.5);
  const tsOf = (r, V) => Math.pow((COS15 * SG * Math.sqrt(r / RN) * Math.pow(V / 1e4, 3)) / EPS_SIGMA, 0.25);
  const hTemp = (V, tLim) => altitudeOf(RN * Math.pow((EPS_SIGMA * Math.pow(tLim, 4)) / (COS15 * SG * Math.pow(V / 1e4, 3)), 2));
  const hQ = (V, q) => altitudeOf((2 * q) / (V * V));

  function pullOutOk(h0, V0, tLim, nLim, qLim) {
    let h = h0, V = V0, g = 0, descended = false;
    const m = W / G0, dt = 0.5;
    for (let i = 0; i < 800; i++) { // 400 s: the first pull-out
      const r = rho(h), q = 0.5 * r * V * V;
      const rr = RE + h, gr = GM / (rr * rr);
      if ((q * S * CN40) / W > nLim || q > qLim || tsOf(r, V) > tLim) return false;
      const L = q * S * CL40, D = q * S * CD40;
      const dV = -D / m - gr * Math.sin(g);
      const dg = (L / m - (gr - (V * V) / rr) * Math.cos(g)) / V;
      V += dV * dt;
      g += dg * dt;
      h += V * Math.sin(g) * dt;
      if (g < -0.002) descended = true;
      if (descended && g >= 0) return true;
      if (h < 0) return false;
      if (V < 3000) return true;
    }
    return true;
  }

  function corridor(limits) {
    const tLim = limits.t || 3200, nLim = limits.nz || 3, qLim = limits.q || 400;
    const out = { temp: [], load: [], q: [], lower: [], ceiling: [], glide: { 0.4: [], 0.9: [] } };
    for (let V = 4000; V <= 27000; V += 250) {
      const ht = hTemp(V, tLim), hl = hQ(V, (nLim * W) / (S * CN40)), hq = hQ(V, qLim);
      out.temp.push([V, ht]);
      out.load.push([V, hl]);
      out.q.push([V, hq]);
      out.lower.push([V, Math.max(ht || 0, hl || 0, hq || 0)]);
      for (const cl of [0.4, 0.9]) out.glide[cl].push([V, eqGlide(V, cl)]);
    }
    for (let V = 6000; V <= 23000; V += 500) {
      const base = Math.max(eqGlide(V, CL40) || 0, hTemp(V, tLim) || 0) + 1000;
      if (!pullOutOk(base, V, tLim, nLim, qLim)) continue;
      let lo = base, hi = base + 200000;
      if (pullOutOk(hi, V, tLim, nLim, qLim)) continue; // no ceiling within 200,000 ft
      for (let k = 0; k < 18; k++) {
        const mid = (lo + hi) / 2;
        if (pullOutOk(mid, V, tLim, nLim, qLim)) lo = mid;
        else hi = mid;
      }
      out.ceiling.push([V, lo]);
    }
    return out;
  }

  // ------------------------------------------------------------------------ a canvas X-Y plot
  class XYPlot {
    constructor(canvas, opts) {
      this.canvas = canvas;
      this.ctx = canvas.getContext("2d");
      this.o = opts;
      this.trace = [];
      this.current = null;
      this.bg = null;
      this.dirty = true;
      this.resize();
      window.addEventListener("resize", () => this.resize());
    }
    resize() {
      const dpr = Math.min(2, window.devicePixelRatio || 1);
      const w = Math.round(this.canvas.clientWidth * dpr), h = Math.round(this.canvas.clientHeight * dpr);
      if (w < 10 || h < 10 || (w === this.canvas.width && h === this.canvas.height)) return;
      this.canvas.width = w;
      this.canvas.height = h;
      this.dpr = dpr;
      this.bg = null;
      this.dirty = true;
    }
    setRange(x0, x1, y0, y1) {
      Object.assign(this.o, { x0, x1, y0, y1 });
      this.bg = null;
      this.dirty = true;
    }
    box() {
      const d = this.dpr || 1, w = this.canvas.width, h = this.canvas.height;
      return { l: 46 * d, r: w - 10 * d, t: 10 * d, b: h - 30 * d, d };
    }
    X(x) { const b = this.box(); return b.l + ((x - this.o.x0) / (this.o.x1 - this.o.x0)) * (b.r - b.l); }
    Y(y) { const b = this.box(); return b.b - ((y - this.o.y0) / (this.o.y1 - this.o.y0)) * (b.b - b.t); }
    line(c, pts, fx, fy) {
      let pen = false;
      c.beginPath();
      for (const [x, y] of pts) {
        if (y === null || x === null || !isFinite(y) || !isFinite(x)) { pen = false; continue; }
        const X = this.X(fx ? fx(x) : x), Y = this.Y(fy ? fy(y) : y);
        if (pen) c.lineTo(X, Y); else c.moveTo(X, Y);
        pen = true;
      }
      c.stroke();
    }
    drawBackground() {
      const w = this.canvas.width, h = this.canvas.height;
      const g = document.createElement("canvas");
      g.width = w; g.height = h;
      const c = g.getContext("2d");
      const b = this.box(), d = b.d, o = this.o;
      c.fillStyle = "#0d1113";
      c.fillRect(0, 0, w, h);
      c.fillStyle = "#10171a";
      c.fillRect(b.l, b.t, b.r - b.l, b.b - b.t);
      c.font = `${11 * d}px "DejaVu Sans Mono", monospace`;
      c.fillStyle = "#8f9a9a";
      c.strokeStyle = "rgba(160,190,190,0.10)";
      c.lineWidth = d;
      c.textAlign = "center";
      c.textBaseline = "top";
      for (let x = Math.ceil(o.x0 / o.dx) * o.dx; x <= o.x1 + 1e-9; x += o.dx) {
        c.beginPath(); c.moveTo(this.X(x), b.t); c.lineTo(this.X(x), b.b); c.stroke();
        c.fillText(o.fx ? o.fx(x) : String(x), this.X(x), b.b + 4 * d);
      }
      c.textAlign = "right";
      c.textBaseline = "middle";
      for (let y = Math.ceil(o.y0 / o.dy) * o.dy; y <= o.y1 + 1e-9; y += o.dy) {
        c.beginPath(); c.moveTo(b.l, this.Y(y)); c.lineTo(b.r, this.Y(y)); c.stroke();
        c.fillText(o.fy ? o.fy(y) : String(y), b.l - 5 * d, this.Y(y));
      }
      c.fillStyle = "#b9b09a";
      c.textAlign = "right";
      c.textBaseline = "bottom";
      c.fillText(o.xlabel || "", b.r, h - 2 * d);
      c.save();
      c.translate(11 * d, b.t);
      c.rotate(-Math.PI / 2);
      c.textAlign = "right";
      c.textBaseline = "top";
      c.fillText(o.ylabel || "", 0, -8 * d);
      c.restore();
      c.save();
      c.beginPath(); c.rect(b.l, b.t, b.r - b.l, b.b - b.t); c.clip();
      if (o.background) o.background(c, this, d);
      c.restore();
      this.bg = g;
    }
    push(x, y) {
      const n = this.trace.length;
      if (n) {
        const [px, py] = this.trace[n - 1];
        if (Math.abs(this.X(x) - this.X(px)) < 0.7 && Math.abs(this.Y(y) - this.Y(py)) < 0.7) {
          this.current = [x, y];
          this.dirty = true;
          return;
        }
      }
      this.trace.push([x, y]);
      if (this.trace.length > 20000) this.trace = this.trace.filter((_, i) => i % 2 === 0);
      this.current = [x, y];
      this.dirty = true;
    }
    clear() { this.trace = []; this.current = null; this.dirty = true; }
    render() {
      if (!this.dirty) return;
      this.dirty = false;
      if (!this.bg) this.drawBackground();
      const c = this.ctx, b = this.box(), d = b.d;
      c.drawImage(this.bg, 0, 0);
      c.save();
      c.beginPath(); c.rect(b.l, b.t, b.r - b.l, b.b - b.t); c.clip();
      if (this.o.overlay) this.o.overlay(c, this, d);
      c.lineJoin = "round";
      // the session's other branches (web/js/branches.js): faded, each labelled at its end
      for (const o of this.branches || []) {
        if (!o.pts.length) continue;
        c.globalAlpha = 0.5;
        c.strokeStyle = o.color;
        c.lineWidth = 1.4 * d;
        this.line(c, o.pts);
        const [x, y] = o.pts[o.pts.length - 1];
        c.globalAlpha = 0.8;
        c.fillStyle = o.color;
        c.font = `${10 * d}px "DejaVu Sans", sans-serif`;
        c.textAlign = "left";
        c.fillText(o.label, this.X(x) + 4 * d, this.Y(y) - 4 * d);
        c.globalAlpha = 1;
      }
      c.strokeStyle = "#ffcf73";
      c.lineWidth = 2 * d;
      this.line(c, this.trace);
      if (this.current) {
        const [x, y] = this.current;
        c.fillStyle = "#fff3c9";
        c.shadowColor = "#ffcf73";
        c.shadowBlur = 8 * d;
        c.beginPath(); c.arc(this.X(x), this.Y(y), 4 * d, 0, 2 * Math.PI); c.fill();
        c.shadowBlur = 0;
      }
      c.restore();
    }
  }

  // ------------------------------------------------------------------------- the two plots
  function corridorPlot(canvas, limits) {
    let cor = corridor(limits);
    const plot = new XYPlot(canvas, {
      x0: 0, x1: 27000, y0: 0, y1: 400000, dx: 5000, dy: 50000,
      fx: (x) => String(x / 1000), fy: (y) => String(y / 1000),
      xlabel: "velocity, 1000 ft/s", ylabel: "altitude, 1000 ft",
      background(c, p, d) {
        // the forbidden region below the lower boundary
        c.fillStyle = "rgba(210, 58, 46, 0.16)";
        c.beginPath();
        c.moveTo(p.X(cor.lower[0][0]), p.Y(0));
        for (const [x, y] of cor.lower) c.lineTo(p.X(x), p.Y(y));
        c.lineTo(p.X(cor.lower[cor.lower.length - 1][0]), p.Y(0));
        c.closePath();
        c.fill();
        c.setLineDash([5 * d, 4 * d]);
        c.lineWidth = 1.2 * d;
        c.strokeStyle = "rgba(255, 140, 110, 0.75)"; p.line(c, cor.temp);
        c.strokeStyle = "rgba(255, 190, 120, 0.75)"; p.line(c, cor.load);
        c.strokeStyle = "rgba(255, 220, 160, 0.55)"; p.line(c, cor.q);
        c.setLineDash([]);
        c.lineWidth = 2.2 * d;
        c.strokeStyle = "#e5483a"; p.line(c, cor.lower);
        c.strokeStyle = "#6cc2ff"; p.line(c, cor.ceiling);
        c.lineWidth = 1.4 * d;
        c.setLineDash([2 * d, 3 * d]);
        c.strokeStyle = "#9ee6b0"; p.line(c, cor.glide[0.4]);
        c.strokeStyle = "#55c47a"; p.line(c, cor.glide[0.9]);
        c.setLineDash([]);
        // labels
        c.font = `${10.5 * d}px "DejaVu Sans", sans-serif`;
        const lab = (text, pts, V, color, dy) => {
          const pt = pts.find((q) => q[0] >= V && q[1] !== null);
          if (!pt) return;
          c.fillStyle = color;
          c.textAlign = "left";
          c.fillText(text, p.X(pt[0]) + 4 * d, p.Y(pt[1]) + (dy || -5) * d);
        };
        lab("recovery ceiling", cor.ceiling, 7000, "#6cc2ff", -6);
        lab("C_L 0.9", cor.glide[0.9], 5200, "#55c47a", -6);
        lab("C_L 0.4", cor.glide[0.4], 5200, "#9ee6b0", 14);
        lab("temperature / load limits", cor.lower, 14500, "#ff8a7a", 16);
      },
    });
    plot.corridor = cor;
    plot.rebuild = (l) => {
      cor = plot.corridor = corridor(l);
      plot.bg = null;
      plot.dirty = true;
      plot.render();
    };
    return plot;
  }

  function trackPlot(canvas) {
    const plot = new XYPlot(canvas, {
      x0: -180, x1: 180, y0: -60, y1: 60, dx: 30, dy: 15,
      fx: (x) => `${x}°`, fy: (y) => `${y}°`,
      xlabel: "longitude", ylabel: "latitude",
      overlay(c, p, d) {
        if (plot.footprint && plot.footprint.length > 2) {
          c.fillStyle = "rgba(108, 194, 255, 0.16)";
          c.strokeStyle = "rgba(108, 194, 255, 0.8)";
          c.lineWidth = 1.2 * d;
          c.beginPath();
          plot.footprint.forEach(([lat, lon], i) => (i ? c.lineTo(p.X(lon), p.Y(lat)) : c.moveTo(p.X(lon), p.Y(lat))));
          if (plot.footprintOpen) { // the predictor's fan: a line of landing points, one dot per bank
            c.stroke();
            c.fillStyle = "rgba(108, 194, 255, 0.9)";
            for (const [lat, lon] of plot.footprint) { c.beginPath(); c.arc(p.X(lon), p.Y(lat), 2.2 * d, 0, 2 * Math.PI); c.fill(); }
          } else {
            c.closePath();
            c.fill();
            c.stroke();
          }
        }
        if (plot.predicted) { // the end point of the present controls: a diamond
          const [lat, lon] = plot.predicted;
          const X = p.X(lon), Y = p.Y(lat), r = 5 * d;
          c.fillStyle = "#6cc2ff";
          c.strokeStyle = "#0b1a26";
          c.lineWidth = 1 * d;
          c.beginPath();
          c.moveTo(X, Y - r); c.lineTo(X + r, Y); c.lineTo(X, Y + r); c.lineTo(X - r, Y); c.closePath();
          c.fill();
          c.stroke();
        }
        if (plot.target) {
          const [lat, lon] = plot.target;
          const X = p.X(lon), Y = p.Y(lat), r = 7 * d;
          c.strokeStyle = "#ff6b5a";
          c.lineWidth = 2 * d;
          c.beginPath();
          c.arc(X, Y, r, 0, 2 * Math.PI);
          c.moveTo(X - 1.8 * r, Y); c.lineTo(X + 1.8 * r, Y);
          c.moveTo(X, Y - 1.8 * r); c.lineTo(X, Y + 1.8 * r);
          c.stroke();
          c.fillStyle = "#ff8a7a";
          c.font = `${11 * d}px "DejaVu Sans", sans-serif`;
          const left = X > p.canvas.width - 60 * d;
          c.textAlign = left ? "right" : "left";
          c.fillText("target", left ? X - 2 * r : X + 2 * r, Y - r);
        }
      },
    });
    // keep the view fitted around the track and the target, in whole 5-degree steps
    plot.fit = function () {
      const pts = plot.trace.concat(plot.target ? [[plot.target[1], plot.target[0]]] : []);
      if (plot.current) pts.push(plot.current);
      if (plot.predicted) pts.push([plot.predicted[1], plot.predicted[0]]);
      if (!pts.length) return;
      let x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
      for (const [x, y] of pts) { x0 = Math.min(x0, x); x1 = Math.max(x1, x); y0 = Math.min(y0, y); y1 = Math.max(y1, y); }
      const cw = plot.canvas.width, ch = plot.canvas.height;
      let sx = Math.max(10, x1 - x0 + 6), sy = Math.max(6, y1 - y0 + 4);
      const aspect = (cw - 56) / Math.max(1, ch - 40);
      if (sx / sy < aspect) sx = sy * aspect; else sy = sx / aspect;
      const cx = (x0 + x1) / 2, cy = (y0 + y1) / 2;
      const step = [5, 10, 15, 30, 45, 60, 90].find((st) => sx / st <= 6) || 90;
      const nx0 = Math.floor((cx - sx / 2) / step) * step, nx1 = Math.ceil((cx + sx / 2) / step) * step;
      const ny0 = Math.floor((cy - sy / 2) / step) * step, ny1 = Math.ceil((cy + sy / 2) / step) * step;
      const o = plot.o;
      if (nx0 !== o.x0 || nx1 !== o.x1 || ny0 !== o.y0 || ny1 !== o.y1) {
        o.dx = step; o.dy = step;
        plot.setRange(nx0, nx1, ny0, ny1);
      }
    };
    return plot;
  }

  // the target from the present position, range to go and heading to the target (sigma_T from
  // east toward north) on a sphere
  function targetFrom(latDeg, lonDeg, rtgNm, sigmaTDeg) {
    if (![latDeg, lonDeg, rtgNm, sigmaTDeg].every((x) => typeof x === "number" && isFinite(x))) return null;
    const r = Math.PI / 180;
    const d = (rtgNm * 6076.115) / RE; // central angle
    const az = (90 - sigmaTDeg) * r; // azimuth from north
    const la = latDeg * r, lo = lonDeg * r;
    const lat2 = Math.asin(Math.sin(la) * Math.cos(d) + Math.cos(la) * Math.sin(d) * Math.cos(az));
    const lon2 = lo + Math.atan2(Math.sin(az) * Math.sin(d) * Math.cos(la), Math.cos(d) - Math.sin(la) * Math.sin(lat2));
    let lonDeg2 = lon2 / r;
    lonDeg2 = ((lonDeg2 + 540) % 360) - 180;
    return [lat2 / r, lonDeg2];
  }

  Object.assign(trfcs, { XYPlot, corridorPlot, trackPlot, corridor, targetFrom, atmosphereRho: rho, _pullOutOk: pullOutOk, _eqGlide: eqGlide });
})();
