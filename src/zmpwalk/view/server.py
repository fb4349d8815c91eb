"""The viewer's web server: a viser server on a checked address, and what it serves.

:func:`start_server` binds ``host:port`` (loopback by default) or refuses with
:class:`PortInUse` (an ``OSError``: the CLI's exit 4) instead of moving to another port as viser
would; ``port = 0`` takes a free one. :func:`open_view` picks what a folder holds: a run
(:class:`~zmpwalk.view.replay.Replay`) or a campaign
(:class:`~zmpwalk.view.campaign.CampaignView`). The page (viser's bundled client) loads nothing
from outside the server: it works offline.
"""

from __future__ import annotations

import contextlib
import errno
import logging
import socket
from pathlib import Path

__all__ = ["start_server", "load_target", "open_view", "PortInUse", "DEFAULT_HOST", "DEFAULT_PORT",
           "url_of"]

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8080


class PortInUse(OSError):
    """The port is taken (or the address cannot be bound)."""


def _check_port(host: str, port: int) -> None:
    if not 0 <= port <= 65535:
        raise ValueError(f"--port must be 0..65535 (0: any free port), got {port}")
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind((host, port))
        except OSError as exc:
            if exc.errno == errno.EADDRINUSE:
                raise PortInUse(f"--port {port}: the port is in use on {host} (choose another "
                                "--port, or 0 for any free port)") from None
            raise PortInUse(f"--host {host}: cannot listen there ({exc.strerror})") from None


def start_server(host: str = DEFAULT_HOST, port: int = DEFAULT_PORT):
    """A started :class:`viser.ViserServer` on exactly ``host:port``."""
    _check_port(host, port)
    import viser

    logging.getLogger("websockets").setLevel(logging.CRITICAL)
    with open_quietly():
        server = viser.ViserServer(host=host, port=port, verbose=False)
    if port and server.get_port() != port:  # taken between the check and the bind
        server.stop()
        raise PortInUse(f"--port {port}: the port is in use on {host} (choose another --port)")
    server.gui.configure_theme(control_width="large", show_logo=False, show_share_button=False)
    server.gui.main_panel.dock_right()  # the controls and curves beside the scene
    return server


@contextlib.contextmanager
def open_quietly():
    """viser prints a banner when it starts; the command prints its own line."""
    import io
    import sys

    saved = sys.stdout
    sys.stdout = io.StringIO()
    try:
        yield
    finally:
        sys.stdout = saved


def url_of(server, host: str) -> str:
    shown = "127.0.0.1" if host in ("0.0.0.0", "") else host
    shown = f"[{shown}]" if ":" in shown else shown
    return f"http://{shown}:{server.get_port()}/"


def load_target(path: str | Path):
    """What ``path`` holds, read and checked before any port is bound: a
    :class:`~zmpwalk.view.data.RunData` or a :class:`~zmpwalk.view.campaign.Campaign`
    (:class:`~zmpwalk.view.data.RunFolderError`, a ``ValueError``, if neither)."""
    from zmpwalk.view.data import is_run_dir, load_run

    path = Path(path)
    if path.is_dir() and not is_run_dir(path) and (path / "results.parquet").exists():
        from zmpwalk.view.campaign import load_campaign

        return load_campaign(path)
    return load_run(path)


def open_view(server, target):
    """Serve ``target`` (:func:`load_target`) in ``server``: a run's replay or a campaign's
    map."""
    from zmpwalk.view.data import RunData

    if isinstance(target, RunData):
        from zmpwalk.view.replay import Replay

        return Replay(server, target)
    from zmpwalk.view.campaign import CampaignView

    return CampaignView(server, target)
