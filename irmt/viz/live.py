"""A live Meshcat viewer: meshcat's server in a child process, on a free port.

:func:`start_viewer` starts the server on the asked web port, or, when that port is taken (or
none is asked), on a free one, with a warning saying which; the returned :class:`LiveViewer`
holds the ``meshcat.Visualizer`` to draw with and the address to open. Nothing here opens a
browser or needs a display. Close it (or use it as a context manager) to stop the server.
"""

from __future__ import annotations

import contextlib
import logging
import os
import selectors
import socket
import subprocess
import sys
import time
from dataclasses import dataclass

import meshcat
from meshcat.visualizer import ViewerWindow

from irmt.viz.errors import VizError

__all__ = ["DEFAULT_PORT", "LiveViewer", "free_port", "port_is_free", "start_viewer"]

log = logging.getLogger(__name__)

DEFAULT_PORT = 7000
"""meshcat's usual web port, tried first when no port is asked."""


def port_is_free(port: int, host: str = "127.0.0.1") -> bool:
    """Whether a TCP server could listen on ``host:port`` now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        try:
            s.bind((host, port))
        except OSError:
            return False
    return True


def free_port(host: str = "127.0.0.1") -> int:
    """A port the system reports free on ``host``."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((host, 0))
        return int(s.getsockname()[1])


@dataclass(eq=False)
class LiveViewer:
    """A running meshcat server: ``visualizer`` draws into it, ``web_url`` is the page to open,
    ``port`` its web port, ``requested_port`` the one asked (differs when that was taken)."""

    visualizer: meshcat.Visualizer
    web_url: str
    port: int
    requested_port: int | None
    process: subprocess.Popen

    def close(self) -> None:
        """Stop the server process (the one this viewer started)."""
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        for stream in (self.process.stdout, self.process.stderr):
            if stream is not None:
                stream.close()

    def __enter__(self) -> LiveViewer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _read_urls(proc: subprocess.Popen, timeout: float) -> tuple[str, str] | None:
    """The server's two address lines, read from its stdout's file descriptor (unbuffered, so
    select() sees every byte) within ``timeout`` [s]."""
    fd = proc.stdout.fileno()
    sel = selectors.DefaultSelector()
    sel.register(fd, selectors.EVENT_READ)
    urls: dict[str, str] = {}
    buf = b""
    deadline = time.monotonic() + timeout
    try:
        while len(urls) < 2:
            left = deadline - time.monotonic()
            if left <= 0 or not sel.select(timeout=left):
                return None
            chunk = os.read(fd, 4096)
            if not chunk:
                return None  # the server exited
            buf += chunk
            *lines, buf = buf.split(b"\n")
            for line in lines:
                key, _, value = line.decode("utf-8", "replace").strip().partition("=")
                if key in ("zmq_url", "web_url"):
                    urls[key] = value
    finally:
        sel.close()
    return urls["zmq_url"], urls["web_url"]


def start_viewer(
    port: int | None = None, host: str = "127.0.0.1", timeout: float = 20.0
) -> LiveViewer:
    """Start meshcat's server on ``port`` (default :data:`DEFAULT_PORT`), or on a free port
    when that one is taken (logged as a warning). Raises :class:`VizError` if no server starts
    within ``timeout`` [s]."""
    wanted = DEFAULT_PORT if port is None else int(port)
    candidates = [wanted] if port_is_free(wanted, host) else []
    candidates += [free_port(host) for _ in range(3)]
    errors = []
    for p in candidates:
        env = dict(os.environ)
        proc = subprocess.Popen(
            [sys.executable, "-u", "-m", "irmt.viz._server", "--port", str(p), "--host", host],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            env=env,
            start_new_session=True,
        )
        urls = _read_urls(proc, timeout)
        if urls is None:
            with contextlib.suppress(Exception):
                proc.kill()
            _, err = proc.communicate(timeout=5)
            errors.append(f"port {p}: {err.decode('utf-8', 'replace').strip()[-300:]}")
            continue
        zmq_url, web_url = urls
        window = ViewerWindow.__new__(ViewerWindow)  # meshcat's own __init__ prints
        window.server_proc = proc
        window.zmq_url = zmq_url
        window.web_url = web_url
        window.connect_zmq()
        vis = meshcat.Visualizer(window=window)
        if p != wanted:
            log.log(
                logging.WARNING if port is not None else logging.INFO,
                "port %d on %s is taken; the viewer serves on port %d instead",
                wanted,
                host,
                p,
            )
        return LiveViewer(
            visualizer=vis, web_url=web_url, port=p, requested_port=port, process=proc
        )
    raise VizError(
        "could not start the meshcat server (" + "; ".join(errors) + "); check that meshcat,"
        " tornado and pyzmq are installed, or write a page instead (--html FILE)"
    )
