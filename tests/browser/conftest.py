"""Browser tests of the pilot cockpit and the instructor console (web/), driven by Playwright's
sync API in Debian's Chromium (never a downloaded browser) against the real cockpit server,
started here as a subprocess on free loopback ports.

Skipped when Playwright or /usr/bin/chromium is missing, except under CI=true (.ci/run sets it
and installs chromium): there every browser test fails instead, so CI cannot pass by skipping
them. Screenshots and measured figures go to artifacts/ (git-ignored).
"""
from __future__ import annotations

import re

import pytest

from tests.browser.browser_support import (  # noqa: F401  (re-exported for older test modules)
    ARTIFACTS, CHROMIUM, CHROMIUM_ARGS, IN_CI, MISSING, ROOT, SCREENSHOTS, TOKEN, Server, WsClient, at_ic,
    free_port, open_pilot, save_artifact)

if not MISSING:
    from playwright import sync_api


@pytest.fixture(scope="session", autouse=True)
def _browser_required():
    """Before any other fixture of the folder: a missing browser skips every browser test, or
    under CI=true fails it (never a skip there)."""
    if MISSING and IN_CI:
        pytest.fail(f"CI=true: {MISSING}: the browser tests must run in CI")
    if MISSING:
        pytest.skip(MISSING)


@pytest.fixture(scope="session")
def server(tmp_path_factory):
    s = Server(tmp_path_factory.mktemp("cockpit")).start()
    yield s
    s.stop()


@pytest.fixture(scope="session")
def playwright():
    with sync_api.sync_playwright() as p:  # one per session: the sync API cannot nest
        yield p


@pytest.fixture(scope="session")
def browser(playwright):
    b = playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
    yield b
    b.close()


@pytest.fixture(scope="session")
def gl_browser(playwright):
    """Chromium with software WebGL (SwiftShader), for the viser page of the 3D view."""
    from tools.scene3d_shots import CHROMIUM_ARGS as GL_ARGS

    b = playwright.chromium.launch(executable_path=CHROMIUM, args=GL_ARGS)
    yield b
    b.close()


@pytest.fixture(scope="session")
def console_log():
    """Every console error and page error of every page, checked at the end of each test."""
    return []


@pytest.fixture
def new_page(browser, console_log, server):
    contexts = []

    def make(path="/", width=1440, height=900):
        ctx = browser.new_context(viewport={"width": width, "height": height})
        contexts.append(ctx)
        page = ctx.new_page()
        page.on("console", lambda m: console_log.append(f"{path}: console.{m.type}: {m.text}") if m.type == "error" else None)
        page.on("pageerror", lambda e: console_log.append(f"{path}: pageerror: {e}"))
        return page

    make.allowed = []  # regular expressions of console errors a test expects (see the restart test)
    start = len(console_log)
    yield make
    for ctx in contexts:
        ctx.close()
    server.wait_no_pilot()
    errors = [e for e in console_log[start:] if not any(re.search(p, e) for p in make.allowed)]
    assert not errors, "console errors:\n" + "\n".join(errors)


@pytest.fixture
def instructor(server):
    c = WsClient(server)
    c.wait_for(lambda m: m.get("type") == "hello")
    yield c
    c.close()
