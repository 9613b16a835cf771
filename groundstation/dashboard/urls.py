"""Ports and URLs of rerun's viewer and web viewer, always on 127.0.0.1 (no rerun import: the CLI uses them)."""

from __future__ import annotations

from urllib.parse import quote, urlparse

from groundstation.errors import InputError

DEFAULT_GRPC_PORT = 9876  # rerun's own defaults, so that `rerun --connect` finds the server
DEFAULT_WEB_PORT = 9090
LOOPBACK = "127.0.0.1"
VIEWER_SCHEMES = ("rerun://", "rerun+http://", "rerun+https://")


def proxy_url(grpc_port: int, host: str = LOOPBACK) -> str:
    """The gRPC URL an SDK or a viewer connects to: rerun+http://127.0.0.1:<port>/proxy."""
    return f"rerun+http://{host}:{grpc_port}/proxy"


def web_viewer_url(web_port: int, grpc_port: int) -> str:
    """The page that opens rerun's web viewer on the recording streamed to grpc_port."""
    return f"http://{LOOPBACK}:{web_port}/?url={quote(proxy_url(grpc_port), safe='')}"


def check_viewer_url(url: str, where: str = "--connect") -> str:
    """`url` if it is a rerun viewer URL (rerun+http://HOST:PORT/proxy); InputError otherwise."""
    if not url.startswith(VIEWER_SCHEMES) or urlparse(url).path != "/proxy":
        raise InputError(f"expected a rerun viewer URL like {proxy_url(DEFAULT_GRPC_PORT)}, found {url!r}", where=where)
    return url
