"""Who may talk to the cockpit server: the addresses it is reached at, the Host names it answers
to, and the page origins whose websockets it accepts.

* **Addresses** (``station_urls``): bound to a wildcard (0.0.0.0, ::), the server prints a URL
  for every non-loopback address of the machine (psutil's list of interface addresses), the
  ones a second computer on the network uses; bound to one address, that address.
* **Host** (``host_allowed``, DNS rebinding): bound to loopback, only loopback names; bound to
  the network, an IP literal (a rebinding attack needs a DNS name), localhost, this machine's
  own names (hostname, FQDN, hostname.local) or the host of an ``--allowed-origin``.
* **Origin** (``origin_allowed``, cross-site websocket hijacking): a browser's websocket must
  come from a page of this server: its Origin names the same host and port the request was sent
  to (the Host header), or a loopback alias of this server's port, or is listed with
  ``--allowed-origin`` (a reverse proxy in front of it). A handshake with no Origin is a
  non-browser client and is allowed (it could forge any header anyway).
"""

from __future__ import annotations

import ipaddress
import socket
from urllib.parse import urlsplit

LOOPBACK_NAMES = ("127.0.0.1", "localhost", "::1")
WILDCARDS = ("0.0.0.0", "::", "")
_DEFAULT_PORT = {"http": 80, "https": 443, "ws": 80, "wss": 443}


def is_wildcard(host: str) -> bool:
    return host in WILDCARDS


def is_loopback_bind(host: str) -> bool:
    return host in LOOPBACK_NAMES


def _url_host(address: str) -> str:
    return f"[{address}]" if ":" in address else address


def machine_addresses(ipv6: bool = True) -> list[str]:
    """Every non-loopback address of this machine's interfaces (IPv4 first), without IPv6
    link-local ones (they need a zone to be reached, no URL a browser takes)."""
    import psutil

    v4, v6 = [], []
    for addrs in psutil.net_if_addrs().values():
        for a in addrs:
            if a.family not in (socket.AF_INET, socket.AF_INET6):
                continue
            try:
                ip = ipaddress.ip_address(a.address.split("%", 1)[0])
            except ValueError:
                continue
            if ip.is_loopback or ip.is_link_local or ip.is_unspecified:
                continue
            (v4 if ip.version == 4 else v6).append(str(ip))
    out = sorted(set(v4), key=lambda s: ipaddress.ip_address(s))
    if ipv6:
        out += sorted(set(v6), key=lambda s: ipaddress.ip_address(s))
    return out


def network_hosts(bind_host: str) -> list[str]:
    """The hosts (URL form) a second computer reaches this server at: none when bound to
    loopback; every non-loopback address of the machine for a wildcard (IPv6 ones only for ::);
    else the bound address itself."""
    if is_loopback_bind(bind_host):
        return []
    if is_wildcard(bind_host):
        return [_url_host(a) for a in machine_addresses(ipv6=bind_host == "::")]
    return [_url_host(bind_host)]


def station_urls(bind_host: str, port: int, token: str) -> list[tuple[str, str]]:
    """(pilot URL, instructor URL) per network host (see network_hosts)."""
    return [(f"http://{h}:{port}/", f"http://{h}:{port}/instructor?token={token}") for h in network_hosts(bind_host)]


def split_host(host_header: str) -> tuple[str, int | None]:
    """'name:port', '[v6]:port', 'name' -> (name lower-cased without brackets, port or None)."""
    h = host_header.strip().lower()
    if h.startswith("["):
        name, _, rest = h[1:].partition("]")
        port = rest[1:] if rest.startswith(":") else ""
    elif h.count(":") == 1:
        name, _, port = h.partition(":")
    else:
        name, port = h, ""
    try:
        return name, int(port) if port else None
    except ValueError:
        return name, -1  # not a port: matches nothing


def normalize_origin(origin: str) -> tuple[str, str, int] | None:
    """'http://Host:8000/' -> ('http', 'host', 8000); None when it is not an http(s) origin."""
    try:
        u = urlsplit(origin.strip())
        port = u.port
    except ValueError:
        return None
    if u.scheme not in ("http", "https") or not u.hostname:
        return None
    return u.scheme, u.hostname.lower(), port if port is not None else _DEFAULT_PORT[u.scheme]


def _own_names() -> set[str]:
    names = {"localhost"}
    try:
        hn = socket.gethostname().lower()
        names |= {hn, f"{hn}.local", socket.getfqdn().lower()}
    except OSError:
        pass
    return names


def _is_ip(name: str) -> bool:
    try:
        ipaddress.ip_address(name)
        return True
    except ValueError:
        return False


class Origins:
    """The Host and Origin rules of one server (bind host, port, the --allowed-origin list)."""

    def __init__(self, bind_host: str, port: int, allowed_origins=()):
        self.bind_host, self.port = bind_host, port
        self.allowed = set()
        for o in allowed_origins:
            n = normalize_origin(o)
            if n is None:
                raise ValueError(f"--allowed-origin {o!r}: not an origin like http://host:port or https://host")
            self.allowed.add(n)
        self._own = _own_names()
        self.loopback_aliases = {(s, h, port) for s in ("http", "https") for h in ("127.0.0.1", "localhost", "::1")}

    def host_allowed(self, host_header: str) -> bool:
        name, _ = split_host(host_header)
        if is_loopback_bind(self.bind_host):
            return name in LOOPBACK_NAMES
        if _is_ip(name) or name in self._own:
            return True
        return any(name == h for _, h, _ in self.allowed)

    def origin_allowed(self, origin: str | None, host_header: str | None) -> bool:
        if origin is None:
            return True  # not a browser
        o = normalize_origin(origin)
        if o is None:
            return False
        if o in self.allowed or o in self.loopback_aliases:
            return True
        if not host_header:
            return False
        name, port = split_host(host_header)
        scheme, oname, oport = o
        # the page's own server: the Origin names the host and port this request was sent to,
        # which is this server's port (a page on another port of the same host is another site)
        return oname == name and oport == (port if port is not None else _DEFAULT_PORT[scheme]) == self.port


__all__ = ["Origins", "machine_addresses", "network_hosts", "normalize_origin", "station_urls", "split_host"]
