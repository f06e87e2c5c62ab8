"""`tcm view FILE.tdms`: the dashboard of a recording, finished or still being written.

The same server ``tcm record --dashboard`` starts as its child (``host.dashboard.server``); the
recorder passes the listening socket and the live channel as inherited descriptors through the
hidden options, and the token through the environment.
"""
from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from host.commands import options as O


def view(
    file: Annotated[Path, typer.Argument(metavar="FILE.tdms", show_default=False, help="The recording.")],
    dashboard_host: O.DashboardHost = O.DEFAULT_DASHBOARD_HOST,
    dashboard_port: O.DashboardPort = 0,
    open_browser: O.OpenBrowser = False,
    listen_fd: Annotated[int | None, typer.Option(hidden=True)] = None,
    live_fd: Annotated[int | None, typer.Option(hidden=True)] = None,
) -> None:
    """Serve the dashboard of a TDMS recording (follows the file while it grows); Ctrl-C ends it."""
    import socket

    from host.dashboard import server as S
    from host.errors import BadInput

    child = listen_fd is not None
    if not child:
        if not file.is_file():
            raise BadInput(f"{file}: no such file" if not file.exists() else f"{file}: not a file")
        with open(file, "rb") as f:
            if f.read(4) != b"TDSm":
                raise BadInput(f"{file}: not a TDMS file")
    sock = socket.socket(fileno=listen_fd) if child else S.listen(dashboard_host, dashboard_port)
    token = S.token_from_env() if child else (S.new_token() if S.needs_token(dashboard_host) else None)
    if not child:
        url = S.url_of(dashboard_host, sock, token)
        typer.echo(f"dashboard of {file}: {url}  (Ctrl-C ends it)")
        if open_browser:
            import webbrowser

            webbrowser.open(url)
    from host.dashboard.live_link import from_fd

    S.serve(file, sock, token=token, live_sock=from_fd(live_fd) if live_fd is not None else None,
            wait_for_file=child)
