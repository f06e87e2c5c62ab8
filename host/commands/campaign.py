"""`tcm campaign run CAMPAIGN.toml --out DIR`: many cases x parameter sets evaluated, summarised,
ranked (docs/campaigns.md). Dask is imported when the command runs, not for ``--help``."""
from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from host.commands import options as O

app = O.app("Campaigns: recordings, CFD exports and OpenFOAM cases evaluated and ranked in one command.")


@app.command("run")
def run(
    campaign_file: Annotated[Path, typer.Argument(metavar="CAMPAIGN.toml", show_default=False,
                                                  help="The campaign: cases, pairs, sweep (docs/campaigns.md).")],
    out: Annotated[Path, typer.Option("--out", "-o", metavar="DIR", show_default=False,
                                      help="Folder for summary.parquet, summary.csv, summary.md and the plots.")],
    scheduler: Annotated[str, typer.Option(metavar="local|serial|tcp://HOST:PORT",
                                           help="local: a Dask LocalCluster sized to the machine; serial: this "
                                                "process, one task after the other; tcp://HOST:PORT: an existing "
                                                "Dask cluster (its workers must reach the campaign's files).")] = "local",
    workers: Annotated[int | None, typer.Option(min=1, metavar="N", show_default=False,
                                                help="local: the number of worker processes (default: one per CPU); "
                                                     "tcp://: wait until N workers are there.")] = None,
    force: O.Force = False,
) -> None:
    """Evaluate every case of a campaign with every parameter set of its sweep; summarise and rank."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from host.analysis.campaign.outputs import OutputSet, CampaignOutputError, output_names, write_outputs
    from host.analysis.campaign.run import run_campaign
    from host.analysis.campaign.schedulers import Runner, check_scheduler
    from host.analysis.campaign.spec import read_campaign

    campaign = read_campaign(campaign_file)
    check_scheduler(scheduler)
    OutputSet(out, output_names(), force=force, error=CampaignOutputError).check_only()
    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn())
    with Runner(scheduler, workers) as runner, Progress(*columns, transient=False) as progress:
        bar = progress.add_task(f"campaign on {scheduler} ({runner.worker_count} worker(s))", total=None)

        def step(total=None):
            if total is not None:
                progress.update(bar, total=total)
            else:
                progress.advance(bar)

        result = run_campaign(campaign, runner, step)
    written = write_outputs(result, out, force=force)
    typer.echo(f"{out}: {len(result.rows)} rows ({len(result.targets)} case(s) x {len(result.parameters)} "
               f"parameter set(s)), {result.failed} failed; {', '.join(p.name for p in written[:6])}")
