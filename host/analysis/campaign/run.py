"""A campaign from its file to its rows: expand the cases, pair them, evaluate every case x
parameter set, compare the pairs (docs/campaigns.md).

Two graphs on one :class:`~host.analysis.campaign.schedulers.Runner`: first one task per case of
the file (a glob is expanded, each file's root properties read, where the workers are), then one
task per target x parameter set and one per compared pair x parameter set (depending on its two
case tasks). The rows come back in the campaign's order (targets as listed, parameter sets in
sweep order) whatever order the tasks finish in.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from host.analysis.campaign import summary as S
from host.analysis.campaign import tasks as T
from host.analysis.campaign.schedulers import Ref, Runner, Task
from host.analysis.campaign.spec import Campaign, CampaignError
from host.errors import BadInput
from host.tdms import layout


@dataclass
class CampaignResult:
    campaign: Campaign
    targets: list
    parameters: list
    rows: list = field(default_factory=list)  # one dict per target x parameter set, in order
    traces: list = field(default_factory=list)  # (t, PMV) of each row, () when it failed
    tdms: list = field(default_factory=list)  # evaluated TDMS bytes of each row (keep_tdms), or None

    @property
    def failed(self) -> int:
        return sum(1 for r in self.rows if r.get(S.ERROR))


def evaluations(campaign: Campaign) -> dict:
    """The evaluation choices of each weights value of the sweep, checked here (a weights file is
    read by the client: the workers need not see it)."""
    from host.recording.evaluation_options import EvaluationOptions

    out = {}
    for w in campaign.sweep["weights"]:
        try:
            out[w] = EvaluationOptions.from_cli(weights=w, draws=campaign.draws)
        except BadInput as exc:
            raise CampaignError(f"{campaign.path}: sweep.weights: {str(exc).removeprefix('--weights ')}") from None
    return out


def pairs_of(campaign: Campaign, targets: list) -> dict:
    """Simulation target name -> measurement target name, from the campaign's pairs.

    A pair by names takes target names, or a case name for all of its files; a pair by ``key``
    joins every measurement with every simulation whose test metadata ``key`` is equal. A
    simulation compared with two measurements is a CampaignError."""
    def named(name):
        return [t for t in targets if t.name == name or t.name.startswith(name + "/")]

    partner: dict = {}

    def join(meas, sim, where):
        if partner.get(sim.name, meas.name) != meas.name:
            raise CampaignError(f"{campaign.path}: {where}: simulation {sim.name!r} would be compared with "
                                f"{partner[sim.name]!r} and {meas.name!r}; pair it by name with one of them")
        partner[sim.name] = meas.name

    for k, pair in enumerate(campaign.pairs):
        where = f"pair[{k}]"
        if pair.key is None:
            for m in named(pair.measurement):
                for s in named(pair.simulation):
                    join(m, s, where)
            continue
        meas = [t for t in targets if t.source == layout.SOURCE_MEASUREMENT and pair.key in t.meta]
        for s in (t for t in targets if t.source == layout.SOURCE_SIMULATION and pair.key in t.meta):
            for m in meas:
                if m.meta[pair.key] == s.meta[pair.key]:
                    join(m, s, f"{where} (key {pair.key} = {s.meta[pair.key]!r})")
    return partner


def expand(campaign: Campaign, runner: Runner, progress=None) -> list:
    """The targets of every case, in the campaign's order (one task per case)."""
    found: dict = {}

    def done(key, result):
        found[key] = result
        if progress:
            progress()

    runner.run([Task(f"expand-{k}", T.expand_case, (case,)) for k, case in enumerate(campaign.cases)], done)
    return [t for k in range(len(campaign.cases)) for t in found[f"expand-{k}"]]


def run_campaign(campaign: Campaign, runner: Runner, progress=None) -> CampaignResult:
    """Evaluate the campaign on ``runner``; ``progress(total)`` is called once with the number of
    tasks, then ``progress()`` after each."""
    config = T.EvaluationConfig(campaign.window_s, campaign.neutral_pmv, evaluations(campaign), campaign.keep_tdms)
    targets = expand(campaign, runner)
    partner = pairs_of(campaign, targets)
    index = {t.name: i for i, t in enumerate(targets)}
    paired = set(partner) | set(partner.values())
    params = campaign.parameter_sets()
    graph = [Task(f"case-{i}-{p}", T.evaluate_case, (t, ps, config, t.name in paired))
             for i, t in enumerate(targets) for p, ps in enumerate(params)]
    graph += [Task(f"pair-{index[s]}-{p}", T.compare_pair, (Ref(f"case-{index[m]}-{p}"), Ref(f"case-{index[s]}-{p}")))
              for s, m in partner.items() for p in range(len(params))]
    result = CampaignResult(campaign, targets, params)
    n = len(params)
    cases: dict = {}
    compared: dict = {}

    def done(key, value):
        kind, i, p = key.split("-")
        (cases if kind == "case" else compared)[int(i) * n + int(p)] = value
        if progress:
            progress()

    if progress:
        progress(len(graph))
    runner.run(graph, done)
    for k in range(len(targets) * n):
        case = cases[k]
        row = dict(case.row)
        if k in compared:
            en = dict(compared[k])
            error = en.pop(S.ERROR, "")
            row.update(en)
            if error and not row[S.ERROR]:
                row[S.ERROR] = error
        result.rows.append(row)
        result.traces.append(case.trace)
        result.tdms.append(case.tdms)
    return result
