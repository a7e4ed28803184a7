"""The pilot's page loaded from a second station: the server bound to 0.0.0.0, the page opened
at 127.0.0.2 (another loopback address, standing in for a second computer) in Chromium; its
websocket goes back to the address the page came from and the page joins as the pilot."""

from __future__ import annotations

import pytest

from tests.browser.browser_support import Server, WsClient, at_ic

SECOND = "127.0.0.2"


@pytest.fixture(scope="module")
def lan_server(tmp_path_factory):
    s = Server(tmp_path_factory.mktemp("lan"), viser=False, host="0.0.0.0").start()
    yield s
    s.stop()


def test_pilot_page_from_a_second_address_connects(browser, lan_server):
    inst = WsClient(lan_server)  # the instructor at 127.0.0.1
    inst.wait_for(lambda m: m.get("type") == "hello")
    at_ic(inst)
    ctx = browser.new_context(viewport={"width": 1280, "height": 800})
    errors = []
    try:
        page = ctx.new_page()
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto(f"http://{SECOND}:{lan_server.port}/?view3d=off")
        page.wait_for_function("window.trfcs && window.trfcs.client && window.trfcs.client.state === 'open'",
                               timeout=20000)
        page.wait_for_function("window.trfcs.telemetryCount > 3", timeout=15000)
        role = page.evaluate("window.trfcs.client.hello.role")
        ws_url = page.evaluate("window.trfcs.client.ws.url")
        inst.press("OP")
        page.wait_for_function("window.trfcs.client.hello && document.querySelector('[data-readout=\"t_s\"]')"
                               " && parseFloat(document.querySelector('[data-readout=\"t_s\"]').textContent) > 0",
                               timeout=15000)
        inst.press("HOLD")
    finally:
        ctx.close()
        inst.close()
    assert role == "pilot"
    assert ws_url.startswith(f"ws://{SECOND}:{lan_server.port}/ws"), ws_url
    assert not errors, errors
