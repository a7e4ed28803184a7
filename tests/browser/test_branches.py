"""The instructor's rewind and the branches in Chromium, on the shared live server: the rewind
from the timeline (a click stands the session in HOLD there), the fly-out, the recordings list as
a tree, the first flight drawn faded behind the branch (strip charts, corridor, ground track) and
the debrief table of the two branches."""

import time

from tests.browser.browser_support import TOKEN, at_ic


def test_rewind_from_the_timeline_overlay_and_debrief(new_page, server, instructor):
    at_ic(instructor)
    instructor.send({"type": "time_scale", "value": 20})
    instructor.press("OP")
    instructor.wait_mode("OP")
    time.sleep(1.5)  # ~30 s of flight
    instructor.press("HOLD")
    instructor.wait_mode("HOLD")
    instructor.press("DUMP")
    flown = instructor.telemetry()["t_s"]
    page = new_page("/instructor")
    page.goto(f"{server.base}/instructor?token={TOKEN}")
    page.wait_for_function("window.trfcs.client && window.trfcs.client.state === 'open'")
    page.wait_for_function("document.querySelectorAll('[data-timeline-mark=dump]').length >= 1", timeout=10000)
    span = float(page.get_attribute("[data-timeline]", "data-span-end"))
    assert abs(span - flown) < 1.5

    # a click at 40 % of the timeline: the session stands in HOLD at that instant
    line = page.locator("[data-timeline]")
    box = line.bounding_box()
    line.click(position={"x": 0.4 * box["width"], "y": box["height"] / 2})  # scrolled into view first
    page.wait_for_function("document.querySelector('[data-rewinding]').textContent.startsWith('standing in HOLD')",
                           timeout=15000)
    page.wait_for_function("document.querySelector('[data-branch]').textContent.includes('standing at the fork')",
                           timeout=10000)
    t = instructor.telemetry()
    assert t["mode"] == "HOLD" and abs(t["t_s"] - 0.4 * span) <= 1.5, t
    parent = page.get_attribute("[data-branch]", "data-parent")
    assert parent

    # fly out from there (the page's OP), then hold: a recorded branch with the parent faded behind it
    page.click('[data-button="OP"]')
    instructor.wait_mode("OP")
    time.sleep(0.6)
    instructor.press("HOLD")
    page.wait_for_function("document.querySelector('[data-branch]').textContent.includes('recording')", timeout=10000)
    page.click('[data-action="list-recordings"]')
    page.wait_for_function(f"document.querySelector('[data-list=recordings] li[data-parent=\"{parent}\"][data-depth=\"1\"]')"
                           " !== null", timeout=10000)
    page.wait_for_function("window.trfcs.plots.corridorPlot.branches && window.trfcs.plots.corridorPlot.branches.length >= 1"
                           " && window.trfcs.plots.corridorPlot.branches[0].pts.length > 10", timeout=10000)
    assert page.locator(f'[data-branch-toggle="{parent}"]').is_checked()
    assert page.evaluate("window.trfcs.plots.trackPlot.branches[0].pts.length") > 10
    page.locator(f'[data-branch-toggle="{parent}"]').uncheck()  # selectable: hidden from the plots
    page.wait_for_function("window.trfcs.plots.corridorPlot.branches.length === 0", timeout=5000)

    # the debrief: one row per branch, the score and its formula
    instructor.press("IC")  # closes nothing: the branch's files are written when the session ends or rewinds
    deb = new_page("/debrief")
    deb.goto(f"{server.base}/debrief?run={parent}&token={TOKEN}")
    deb.wait_for_function("document.body.dataset.loaded === 'true'", timeout=15000)
    rows = deb.locator("[data-branch-row]")
    assert rows.count() >= 2
    assert deb.locator(f'[data-branch-row="{parent}"] [data-cell=score]').text_content().strip() not in ("", "–")
    assert "score =" in deb.locator("[data-score-formula]").text_content()
    assert deb.locator("[data-debrief-chart] canvas").count() >= 1
