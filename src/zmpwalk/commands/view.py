"""``zmpwalk view``: replay a run (or a campaign's runs) in the browser.

``zmpwalk view RUN_DIR`` serves a page that replays the run in 3D with its curves and metrics
(:mod:`zmpwalk.view`); ``zmpwalk view CAMPAIGN_DIR`` the survival map of a ``zmpwalk sweep``
folder, each run clickable into its replay. Loopback (127.0.0.1) unless ``--host``; port 8080
unless ``--port`` (0: any free port). Serves until Ctrl-C.

Exit status: 2 for a folder that holds no run or a run of an older zmpwalk (missing log
columns), 4 for a port in use or an address that cannot be listened on, 130/143 when stopped
by SIGINT/SIGTERM (the normal end of a server).
"""

from __future__ import annotations

import argparse
import threading

from zmpwalk.commands._options import EXIT_HELP


def register(sub: argparse._SubParsersAction) -> None:
    from zmpwalk.view.server import DEFAULT_HOST, DEFAULT_PORT

    p = sub.add_parser(
        "view",
        help="replay a run (or a campaign's runs) in 3D in the browser",
        description="Serve a page that replays the run in RUN_DIR (written by zmpwalk walk) in "
        "3D: the body, feet and support polygon, ZMP, CoM and capture point with trails, "
        "pushes, a time slider, the Figs. 11-13 curves and the metrics. A folder written by "
        "zmpwalk sweep shows its push-survival map; click a run to replay it. The page works "
        "offline; open the printed address (over SSH: ssh -L PORT:127.0.0.1:PORT HOST).",
        epilog=EXIT_HELP,
    )
    p.add_argument("run_dir", metavar="RUN_DIR", help="a run folder (zmpwalk walk --out) or a "
                   "campaign folder (zmpwalk sweep --out)")  # fmt: skip
    p.add_argument("--port", type=int, default=DEFAULT_PORT,
                   help=f"TCP port (default {DEFAULT_PORT}; 0: any free port)")  # fmt: skip
    p.add_argument("--host", default=DEFAULT_HOST,
                   help=f"address to listen on (default {DEFAULT_HOST}, this machine only; "
                   "0.0.0.0 listens on every interface: anyone who reaches it sees the page)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from zmpwalk.view.server import load_target, open_view, start_server, url_of

    target = load_target(args.run_dir)  # bad input: exit 2 before any port is bound
    server = start_server(args.host, args.port)
    view = None
    try:
        view = open_view(server, target)
        print(f"zmpwalk view: serving {args.run_dir} at {url_of(server, args.host)} "
              "(Ctrl-C stops)", flush=True)  # fmt: skip
        threading.Event().wait()
    finally:
        if view is not None:
            view.close()
        server.stop()
