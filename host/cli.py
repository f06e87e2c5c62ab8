"""The `tcm` command line."""
import typer

app = typer.Typer(no_args_is_help=True, add_completion=False, help="Thermal comfort manikin host tool.")


@app.callback()
def main() -> None:
    """Thermal comfort manikin: record, inspect, evaluate, replay and compare."""
