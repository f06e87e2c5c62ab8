"""The `tcm` command line: one app, commands registered from host/commands, errors in one line.

Exit codes: 0 done, 1 the run failed, 2 bad input. ``--debug`` shows tracebacks. Importing this
module (and so ``tcm --help``) loads typer and the thin command modules only: each command
imports what it needs (numpy, npTDMS, rich, matplotlib, ...) when it runs (bench/startup.py).
"""
from __future__ import annotations

import sys

import typer

from host.commands import campaign as campaign_cmd
from host.commands import compare as compare_cmd
from host.commands import demo as demo_cmd
from host.commands import devices, replay as replay_cmd
from host.commands import evaluate as evaluate_cmd
from host.commands import export as export_cmd
from host.commands import report as report_cmd
from host.commands import firmware as firmware_cmd
from host.commands import inspect as inspect_cmd
from host.commands import probes as probes_cmd
from host.commands import record as record_cmd
from host.commands import view as view_cmd
from host.commands.options import app as make_app
from host.errors import BadInput, RunFailed

app = make_app("Thermal comfort manikin: record, inspect, evaluate, replay, compare and export.")
_state = {"debug": False}


@app.callback()
def _options(debug: bool = typer.Option(False, "--debug", help="Show tracebacks on errors.")) -> None:
    _state["debug"] = debug


app.command("demo")(demo_cmd.demo)
app.command("record")(record_cmd.record)
app.command("view")(view_cmd.view)
app.command("replay")(replay_cmd.replay)
app.command("evaluate")(evaluate_cmd.evaluate)
app.command("compare")(compare_cmd.compare)
app.command("report")(report_cmd.report)
app.command("export")(export_cmd.export)
app.command("inspect")(inspect_cmd.inspect)
app.command("ports")(devices.ports)
app.add_typer(probes_cmd.app, name="probes")
app.add_typer(campaign_cmd.app, name="campaign")
app.add_typer(firmware_cmd.app, name="firmware")
app.command("virtual", epilog=devices.VIRTUAL_EPILOG)(devices.virtual)
app.command("examples")(demo_cmd.examples)


def main(argv: list[str] | None = None) -> None:
    """Entry point of the `tcm` console script."""
    try:
        app(args=argv, prog_name="tcm")
    except (BadInput, RunFailed) as exc:
        if _state["debug"]:
            raise
        print(f"tcm: error: {exc}", file=sys.stderr)
        sys.exit(2 if isinstance(exc, BadInput) else 1)
