"""Screenshots of the 3D view (cockpit/scene3d.py) in its four camera modes at chosen instants of a
flown entry, in headless Chromium with software WebGL (SwiftShader): the pictures of docs/cockpit.md.

    python tools/scene3d_shots.py RUN_DIR [--times 150,600,1650] [--out docs/img] [--size 960x600]
                                  [--scenario nominal] [--views chase,cockpit,orbit,globe]

RUN_DIR is a batch run folder (``python run_sim.py batch nominal --out RUN_DIR``); its
telemetry.parquet is fed to the scene as the core would feed it (the flown track up to each
instant, then the frame of that instant; the orbit shot after a mouse drag across the view).
Writes ``scene3d_VIEW_tNNNN.png`` and prints what each shot shows (the glider's share of the view's width in the chase mode, from the browser's camera).
"""

from __future__ import annotations

import argparse
import math
import pathlib
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from cockpit.pacing import LatestSlot  # noqa: E402
from cockpit.scene3d import VIEWS, Scene3D  # noqa: E402
from sim_core import variables as C  # noqa: E402

CHROMIUM = "/usr/bin/chromium"
# software WebGL: SwiftShader through ANGLE (no GPU on the build machines)
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--use-angle=swiftshader", "--use-gl=angle",
                 "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def load_rows(run_dir: pathlib.Path) -> np.ndarray:
    import pyarrow.parquet as pq

    table = pq.read_table(run_dir / "telemetry.parquet")
    cols = []
    for name in C.CHANNEL_NAMES:
        col = table.column(name).to_pylist()
        if name == "mode":
            col = [0.0 if isinstance(v, str) else v for v in col]
        cols.append(np.asarray(col, float))
    return np.column_stack(cols)


def wait_client(scene: Scene3D, timeout=60.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        for client in scene.server.get_clients().values():
            try:
                client.camera.aspect
                return client
            except AssertionError:
                pass
        time.sleep(0.1)
    raise RuntimeError("the viser page did not connect")


def feed(scene: Scene3D, slot: LatestSlot, rows: np.ndarray, t_s: float, seq: int):
    i = int(np.searchsorted(rows[:, C.CH_T_S], t_s))
    i = min(i, len(rows) - 1)
    scene.load_track(rows[: i + 1])
    slot.put({"seq": seq, "row": rows[i], "t_s": float(rows[i, C.CH_T_S])})
    return rows[i]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dir", type=pathlib.Path)
    ap.add_argument("--times", default="150,600,1650")
    ap.add_argument("--out", type=pathlib.Path, default=ROOT / "docs" / "img")
    ap.add_argument("--size", default="960x600")
    ap.add_argument("--scenario", default="nominal", help="the run's scenario (for its target)")
    ap.add_argument("--views", default=",".join(VIEWS), help="which camera modes to shoot")
    ap.add_argument("--settle", type=float, default=2.5, help="seconds each shot is left to render")
    a = ap.parse_args(argv)
    from playwright.sync_api import sync_playwright

    rows = load_rows(a.run_dir)
    w, h = (int(x) for x in a.size.split("x"))
    a.out.mkdir(parents=True, exist_ok=True)
    slot = LatestSlot()
    scene = Scene3D(slot, port=0).start()
    if scene.error:
        raise SystemExit(scene.error)
    scene.set_target(*_target_of(a.scenario))
    seq = 0
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
            page = browser.new_page(viewport={"width": w, "height": h})
            feed(scene, slot, rows, float(a.times.split(",")[0]), seq)
            page.goto(scene.url())
            wait_client(scene)
            time.sleep(3.0)
            # viser's "software WebGL" notice would cover a corner of every shot
            page.add_style_tag(content="div[class*=mantine-Notification] { display: none !important; }")
            for t in (float(x) for x in a.times.split(",")):
                for view in a.views.split(","):
                    seq += 1
                    row = feed(scene, slot, rows, t, seq)
                    scene.set_view(view)
                    time.sleep(a.settle)
                    if view == "orbit":  # turn it with the mouse: a drag across the view, then let it follow
                        page.mouse.move(w * 0.45, h * 0.5)
                        page.mouse.down()
                        page.mouse.move(w * 0.75, h * 0.42, steps=12)
                        page.mouse.up()
                        time.sleep(a.settle)
                    path = a.out / f"scene3d_{view}_t{int(round(row[C.CH_T_S])):04d}.png"
                    if scene.error:
                        raise SystemExit(f"the scene failed: {scene.error}")
                    page.screenshot(path=str(path))
                    print(f"{path.name}: t = {row[C.CH_T_S]:.0f} s, h = {row[C.CH_H_FT]:,.0f} ft, "
                          f"alpha {row[C.CH_ALPHA_DEG]:.1f}, bank {row[C.CH_BANK_DEG]:.1f}, Ts {row[C.CH_TS_R]:.0f} R"
                          + (f", glider {scene.chase_span_fraction():.2f} of the width" if view == "chase" else ""))
            browser.close()
    finally:
        scene.stop()
    return 0


def _target_of(scenario: str):
    from sim_core.scenario import load_scenario

    sc = load_scenario(scenario)
    return sc.target_lat_deg, sc.target_lon_deg


if __name__ == "__main__":
    sys.exit(main())
