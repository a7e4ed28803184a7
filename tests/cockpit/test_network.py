"""Two stations on a network: the server on ``--host 0.0.0.0``, the pilot at a second address
of the machine (127.0.0.2: another loopback address standing in for a second computer; these
tests never leave 127.0.0.0/8), the instructor at 127.0.0.1. The page and its websocket come
from 127.0.0.2 (client sockets bound there, so the server sees that peer); a foreign Origin is
still refused; a reverse proxy's origin is accepted only when listed (--allowed-origin); the
token comes from a file and is never in the log but for the instructor's URLs at start."""

from __future__ import annotations

import asyncio
import json
import re
import shutil
import subprocess

import httpx
import pytest
import websockets

from tests.cockpit.helpers import Client, ServerProcess, press, run, wait_mode

SECOND = "127.0.0.2"  # the second station
TOKEN_IN_FILE = "net-token-7f3a9c1e5b"
PROXY = "https://sim.example"


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    root = tmp_path_factory.mktemp("network")
    token_file = root / "token.txt"
    token_file.write_text(TOKEN_IN_FILE + "\n")
    srv = ServerProcess(root / "runs", token_args=("--token-file", str(token_file)),
                        extra=("--host", "0.0.0.0", "--allowed-origin", PROXY, "--log-level", "info"))
    yield srv
    srv.stop()


def second_http(port: int) -> httpx.Client:
    """An HTTP client whose socket is bound to the second station's address."""
    return httpx.Client(base_url=f"http://{SECOND}:{port}", transport=httpx.HTTPTransport(local_address=SECOND),
                        timeout=10)


async def second_ws(port: int, role: str, origin: str | None = "page", **kw):
    """A websocket from the second station, with the Origin its page would send."""
    if origin == "page":
        origin = f"http://{SECOND}:{port}"
    return await Client.connect(f"ws://{SECOND}:{port}/ws?role={role}", local_addr=(SECOND, 0),
                                **({"origin": origin} if origin else {}), **kw)


def test_second_station_flies_the_session_with_the_instructor(server):
    with second_http(server.port) as http:
        page = http.get("/")
        assert page.status_code == 200 and "<html" in page.text.lower()
        assert http.get("/static/js/client.js").status_code == 200

    async def go():
        inst = await Client.connect(server.url("instructor", TOKEN_IN_FILE), origin=f"http://127.0.0.1:{server.port}")
        pilot = await second_ws(server.port, "pilot")
        assert pilot.hello["role"] == "pilot" and inst.hello["role"] == "instructor"
        await press(inst, "IC")
        assert (await inst.request({"type": "time_scale", "value": 20}))["type"] == "ack"
        assert (await pilot.request({"type": "control", "mode": "manual"}))["type"] == "ack"
        await press(inst, "OP")
        m0 = await wait_mode(pilot, "OP")
        r = await pilot.request({"type": "slider", "name": "bank_trim", "value": 12.5})
        assert r["type"] == "ack", r
        await asyncio.sleep(1.5)
        m1 = await pilot.latest()
        seen = await inst.latest()
        await press(inst, "HOLD")
        await asyncio.sleep(1.2)  # a status published after the slider took effect
        status = inst.status
        await pilot.close()
        await inst.close()
        return m0, m1, seen, status

    m0, m1, seen, status = run(go())
    assert m1["t_s"] > m0["t_s"] + 10.0  # 1.5 s at 20x: the session flew, seen from the second station
    assert seen["mode"] == "OP" and seen["t_s"] >= m0["t_s"]
    assert status["control"] == "manual" and abs(status["sliders"]["bank_trim"] - 12.5) < 1e-9


@pytest.mark.parametrize("origin", [
    "http://evil.example:{port}",  # another site, even on our port
    "http://{second}:1",  # the second station's address on another port: another site
    "http://127.0.0.3:{port}",  # not the host the request was sent to
    "null",  # a sandboxed or file:// page
    "https://sim.example.evil:{port}",
])
def test_foreign_origin_refused_on_the_network(server, origin):
    origin = origin.format(port=server.port, second=SECOND)

    async def go():
        with pytest.raises(websockets.InvalidStatus) as e:
            await websockets.connect(f"ws://{SECOND}:{server.port}/ws?role=pilot", origin=origin,
                                     local_addr=(SECOND, 0))
        return e.value.response.status_code

    assert run(go()) == 403


def test_listed_proxy_origin_accepted_and_dns_names_checked(server):
    async def go():
        # a reverse proxy at https://sim.example forwards Host: sim.example and the page's Origin
        # (the URL names the proxy; the socket goes to the server: host= / port=)
        via_proxy = dict(host="127.0.0.1", port=server.port)
        ok = await Client.connect("ws://sim.example/ws?role=observer", origin=PROXY, **via_proxy)
        assert ok.hello["role"] == "observer"
        await ok.close()
        with pytest.raises(websockets.InvalidStatus) as e:
            await websockets.connect("ws://sim.example/ws?role=observer", origin="https://other.example", **via_proxy)
        return e.value.response.status_code

    assert run(go()) == 403
    # DNS rebinding: a name that is not this machine's nor a listed origin's is refused even
    # on a network bind; IP literals and the listed proxy's name are served
    assert httpx.get(server.base + "/", headers={"Host": f"rebind.evil.example:{server.port}"}).status_code == 400
    assert httpx.get(server.base + "/", headers={"Host": "sim.example"}).status_code == 200
    with second_http(server.port) as http:
        assert http.get("/api/status").status_code == 200


def _ip_addresses() -> list[str] | None:
    """The machine's non-loopback IPv4 addresses as `ip -j addr` lists them (independently of
    the psutil list the server uses); None without iproute2."""
    if shutil.which("ip") is None:
        return None
    data = json.loads(subprocess.run(["ip", "-j", "addr"], capture_output=True, text=True, check=True).stdout)
    return [a["local"] for link in data for a in link.get("addr_info", ())
            if a.get("family") == "inet" and not a["local"].startswith("127.")]


def test_prints_every_address_and_the_token_only_at_start(server):
    async def go():  # requests that carry the token, which uvicorn's info log would show
        inst = await Client.connect(server.url("instructor", TOKEN_IN_FILE))
        await inst.close()
        bad = await websockets.connect(server.url("instructor", TOKEN_IN_FILE + "x"))
        await bad.wait_closed()
    run(go())
    assert httpx.get(f"{server.base}/instructor?token={TOKEN_IN_FILE}").status_code == 200
    assert httpx.get(f"{server.base}/api/runs?token={TOKEN_IN_FILE}").status_code == 200
    server.log.flush()
    text = server.log_path.read_text()
    assert "WebSocket /ws" in text or "GET /instructor" in text, text[-3000:]  # the access log is on
    head, sep, _ = text.partition("starting (")
    assert sep, text[:2000]
    addresses = _ip_addresses()
    if addresses is not None:
        assert addresses, "no network address on this machine to test with"
        for a in addresses:
            assert re.search(rf"^  pilot cockpit:\s+http://{re.escape(a)}:{server.port}/$", head, re.M), head
            assert f"  instructor station: http://{a}:{server.port}/instructor?token={TOKEN_IN_FILE}" in head, head
    # the instructor URLs at start (127.0.0.1 and one per address), and nowhere after
    assert text.count(TOKEN_IN_FILE) == head.count(TOKEN_IN_FILE) == 1 + (len(addresses) if addresses else 0), text
    assert "token=[redacted]" in text
