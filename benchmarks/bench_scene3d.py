#!/usr/bin/env python3
"""The 3D view's cost: the pacing with the view off, on with nobody looking, and on with the viser
page open in headless Chromium (software WebGL, SwiftShader) in each camera mode; and that page's
frame rate.

Every segment flies the nominal entry from IC at 20x for ``--seconds`` of wall time (so each sees
the same stretch of flight) and reports (measured, never asserted): the pacer's overruns, its
lateness p50 / p99 over the segment's slices and compute p50, the scene thread's update rate and
cost (its own status), and, with a viewer, the viser page's rendered frames a second
(requestAnimationFrame in the page). The server is ``python run_sim.py serve`` (a subprocess);
the segments alternate in one run so that they share the machine's load (report ratios).

    /work/venv/bin/python benchmarks/bench_scene3d.py [--seconds 15] [--size 960x600] [--json PATH]
"""

from __future__ import annotations

import argparse
import asyncio
import json
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.bench_pacing import TOKEN, Reader, Server, print_load_average  # noqa: E402
from cockpit.protocol import VIEWS  # noqa: E402
from tools.scene3d_shots import CHROMIUM, CHROMIUM_ARGS  # noqa: E402

FPS_JS = """(secs) => new Promise((done) => { let n = 0; const t0 = performance.now();
  function f() { n++; if (performance.now() - t0 < secs * 1000) requestAnimationFrame(f);
                 else done(n / ((performance.now() - t0) / 1000)); }
  requestAnimationFrame(f); })"""


async def segment(srv, inst, seconds, page=None):
    """IC, OP at 20x, then ``seconds`` of flight: the pacer's and the scene's figures."""
    await inst.request({"type": "button", "name": "IC"})
    await asyncio.sleep(0.5)
    await inst.request({"type": "button", "name": "OP"})
    await asyncio.sleep(1.0)
    s0 = (await inst.request({"type": "debug", "action": "stats"}))["result"]
    if page is not None:
        fps = await page.evaluate(FPS_JS, seconds)
    else:
        await asyncio.sleep(seconds)
        fps = None
    s1 = (await inst.request({"type": "debug", "action": "stats"}))["result"]
    scene = srv.status().get("scene3d") or {}
    return {"overruns": s1["overruns"] - s0["overruns"], "slices": s1["slices"] - s0["slices"],
            "late_p50_ms": s1["p50_ms"], "late_p99_ms": s1["p99_ms"], "compute_p50_ms": s1["compute_p50_ms"],
            "scene_hz": scene.get("rate_hz"), "scene_update_p50_ms": scene.get("update_p50_ms"),
            "scene_update_max_ms": scene.get("update_max_ms"), "viser_page_fps": fps}


async def main_async(a):
    from playwright.async_api import async_playwright

    w, h = (int(x) for x in a.size.split("x"))
    rows = {}
    with tempfile.TemporaryDirectory() as tmp:
        off = Server(Path(tmp) / "off", viser=False)
        on = Server(Path(tmp) / "on", viser=True)
        try:
            i_off = await Reader.open(off.url("instructor", TOKEN))
            i_on = await Reader.open(on.url("instructor", TOKEN))
            for inst in (i_off, i_on):
                await asyncio.sleep(0.3)
                assert (await inst.request({"type": "time_scale", "value": 20}))["type"] == "ack"
            rows["view off"] = await segment(off, i_off, a.seconds)
            rows["view on, no viewer"] = await segment(on, i_on, a.seconds)
            async with async_playwright() as p:
                browser = await p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
                page = await browser.new_page(viewport={"width": w, "height": h})
                await page.goto(on.status()["scene3d"]["url"])
                await page.wait_for_timeout(5000)
                for view in VIEWS:
                    await i_on.request({"type": "view3d", "view": view})
                    rows[f"view on, viewer: {view}"] = await segment(on, i_on, a.seconds, page)
                await browser.close()
            rows["view off (again)"] = await segment(off, i_off, a.seconds)
            for inst in (i_off, i_on):
                await inst.request({"type": "button", "name": "HOLD"})
                await inst.close()
        finally:
            off.stop()
            on.stop()
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=15.0)
    ap.add_argument("--size", default="960x600", help="the viser page's viewport")
    ap.add_argument("--json", type=Path)
    a = ap.parse_args(argv)
    rows = asyncio.run(main_async(a))
    base = rows["view off"]
    print(f"{'segment':28s} {'overruns':>8s} {'slices':>7s} {'late p50':>9s} {'late p99':>9s} {'compute':>8s} "
          f"{'scene Hz':>8s} {'upd p50':>8s} {'upd max':>8s} {'page fps':>8s}")
    for name, r in rows.items():
        f = lambda v, fmt: (fmt % v) if v is not None else "-"  # noqa: E731
        print(f"{name:28s} {r['overruns']:8d} {r['slices']:7d} {r['late_p50_ms']:8.2f}m {r['late_p99_ms']:8.2f}m "
              f"{r['compute_p50_ms']:7.2f}m {f(r['scene_hz'], '%8.1f')} {f(r['scene_update_p50_ms'], '%7.2f')}m "
              f"{f(r['scene_update_max_ms'], '%7.1f')}m {f(r['viser_page_fps'], '%8.1f')}")
    for name, r in rows.items():
        if name != "view off":
            print(f"{name}: late p99 x{r['late_p99_ms'] / max(1e-9, base['late_p99_ms']):.2f}, compute p50 "
                  f"x{r['compute_p50_ms'] / max(1e-9, base['compute_p50_ms']):.2f} of the view off")
    print_load_average()
    if a.json:
        a.json.write_text(json.dumps(rows, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
