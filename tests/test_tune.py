"""``zmpwalk tune`` on a real distributed.LocalCluster (loopback, 2 worker processes): a tiny
study of 3-step walks writes a best.toml the config loader reads, one trial row per trial whose
objective is the one computed again from the walks' rows, a held-out proof; a resumed study runs
only the missing trials; an interrupted one keeps its finished trials and re-runs the one it cut
with the same parameters; a bad spec exits 2 before any trial, naming the key."""

from __future__ import annotations

import io
import json
import logging

import pandas as pd
import pytest

from zmpwalk.campaign.store import read_results
from zmpwalk.cli import main
from zmpwalk.config import config_from_mapping, load_config
from zmpwalk.tune import load_tune_spec, run_tune
from zmpwalk.tune.objectives import METRICS

pytestmark = pytest.mark.slow

distributed = pytest.importorskip("distributed")

SPEC = """\
[study]
trials = 3
sampler = "{sampler}"
seed = 0
startup_trials = 2
parallel = {parallel}
[params]
"balance.dcm_damping" = {{ low = 0.5, high = 2.0, log = true }}
"balance.step_excess[0]" = {{ low = 0.0, high = 0.04 }}
"balance.landing_replan" = {{ choices = ["off", "offset"] }}
[[objectives]]
name = "push_survival"
batch = "pushed"
metric = "survived"
direction = "maximize"
[[constraints]]
name = "steady_falls"
batch = "steady"
metric = "fell"
stat = "sum"
max = 0
[search.pushed.axes]
"engine.steps" = 3
[search.pushed.pushes]
impulse_ns = [1.0, 3.5]
direction_deg = 90
phase = "single_mid"
after_s = 0.5
[search.steady.axes]
"engine.steps" = 3
"sensors.seed" = [0]
[proof.pushed.axes]
"sensors.seed" = 1
[proof.steady.axes]
"sensors.seed" = [1]
"""


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None,
                                  silence_logs=logging.ERROR) as c:  # fmt: skip
        yield c


TRACKING = """
[[objectives]]
name = "zmp_rmse_y"
batch = "pushed"
metric = "zmp_rmse_m_y"
direction = "minimize"
"""


def _spec_file(tmp_path, sampler="tpe", parallel=1, text=None):
    path = tmp_path / "tune.toml"
    path.write_text(text if text is not None else SPEC.format(sampler=sampler, parallel=parallel))
    return path


def _survival(rows: pd.DataFrame) -> float:
    """Share of walks without error that did not fall: computed here from the walk rows."""
    stood = rows["error"].isna() & (rows["fell"] == False)  # noqa: E712 - a pandas mask
    return float(stood.mean())


def test_tiny_study_best_toml_trials_table_proof_and_resume(tmp_path, cluster, capsys):
    # two objectives (TPE on a Pareto front): survival first, then ZMP tracking
    path = _spec_file(tmp_path, text=SPEC.format(sampler="tpe", parallel=1) + TRACKING)
    out = tmp_path / "study"
    argv = ["tune", str(path), "--out", str(out), "--scheduler", cluster.scheduler_address,
            "--no-progress"]  # fmt: skip
    assert main(argv) == 0
    assert "best trial" in capsys.readouterr().out
    spec = load_tune_spec(path)
    trials = pd.read_parquet(out / "trials.parquet")
    assert list(trials["number"]) == [0, 1, 2]  # one row per trial
    assert set(trials["state"]) == {"complete"}
    walks = read_results(out / "walks.parquet")
    assert set(METRICS) <= set(walks.columns)  # every metric an objective may name is a column
    assert walks["error"].isna().all() and walks["worker"].nunique() == 2
    by_key = walks.set_index("run_key")
    for _, t in trials.iterrows():  # each trial's objective, again from its walks' rows
        params = {p.name: t[p.name] for p in spec.params}
        cfg = config_from_mapping(spec.config_mapping(params))
        batches = spec.batches(cfg)
        pushed = by_key.loc[[r.key for r in batches["pushed"].runs]]
        assert t["push_survival"] == pytest.approx(_survival(pushed))
        assert t["zmp_rmse_y"] == pytest.approx(pushed["zmp_rmse_m_y"].mean())
        steady = by_key.loc[[r.key for r in batches["steady"].runs]]
        assert t["constraint.steady_falls"] == pytest.approx(1.0 - _survival(steady))
    assert trials.loc[0, "base_configuration"]  # trial 0: the base configuration
    assert trials.loc[0, "balance.dcm_damping"] == 1.0
    summary = json.loads((out / "summary.json").read_text())
    best = summary["best"]
    feasible = trials[trials["feasible"]]  # chosen: best survival, then the best tracking
    top = feasible[feasible["push_survival"] == feasible["push_survival"].max()]
    assert best["trial"] == top.sort_values(["zmp_rmse_y", "number"])["number"].iloc[0]
    assert best["trial"] in summary["pareto_front"]
    cfg = load_config(out / "best.toml")  # what --config reads
    assert cfg.balance.dcm_damping == pytest.approx(best["params"]["balance.dcm_damping"])
    assert cfg.balance.step_excess[0] == pytest.approx(best["params"]["balance.step_excess[0]"])
    assert cfg.balance.landing_replan == best["params"]["balance.landing_replan"]
    for side in ("best", "defaults"):  # the proof walks, scored from their own rows
        rows = read_results(out / "proof" / side / "pushed")
        assert len(rows) == 2
        proof = summary["proof"][side]
        assert proof["objectives"]["push_survival"] == pytest.approx(_survival(rows))
        assert proof["batches"]["steady"]["walks"] == 1
    assert {"history.png", "importances.png", "pareto_front.png"} <= set(summary["plots"])
    assert (out / "history.png").stat().st_size > 0
    walks_before = len(walks)

    # resumed with a larger target: only the missing trial runs
    stream = io.StringIO()
    more = run_tune(spec, out, trials=4, scheduler=cluster.scheduler_address, progress=False,
                    stream=stream, proof=False)  # fmt: skip
    assert (more.done_before, more.ran) == (3, 1)
    assert "3 already in" in stream.getvalue()
    assert list(pd.read_parquet(out / "trials.parquet")["number"]) == [0, 1, 2, 3]
    assert len(read_results(out / "walks.parquet")) == walks_before + more.walks_run
    # and once more: nothing to run
    again = run_tune(spec, out, trials=4, scheduler=cluster.scheduler_address, progress=False,
                     stream=io.StringIO(), proof=False)  # fmt: skip
    assert (again.ran, again.walks_run) == (0, 0)


def test_interrupted_study_keeps_finished_trials_and_reruns_the_cut_one(tmp_path, cluster):
    spec = load_tune_spec(_spec_file(tmp_path, sampler="random", parallel=2))
    out = tmp_path / "study"
    finished: list[int] = []

    def stop_after_first(number, state):  # Ctrl-C while the second trial is in flight
        finished.append(number)
        raise KeyboardInterrupt

    cut = run_tune(spec, out, trials=2, scheduler=cluster.scheduler_address, progress=False,
                   stream=io.StringIO(), proof=False, on_trial=stop_after_first)  # fmt: skip
    assert cut.interrupted and cut.exit_code == 130 and finished
    table = pd.read_parquet(out / "trials.parquet").set_index("number")
    assert table.loc[finished[0], "state"] == "complete"
    cut_trial = table[table["interrupted"]]
    assert len(cut_trial) == 1 and cut_trial["state"].iloc[0] == "fail"
    queued = table[table["retry_of"] == cut_trial.index[0]]
    assert len(queued) == 1 and queued["state"].iloc[0] == "waiting"
    resumed = run_tune(spec, out, trials=2, scheduler=cluster.scheduler_address, progress=False,
                       stream=io.StringIO(), proof=False)  # fmt: skip
    assert (resumed.done_before, resumed.ran) == (1, 1)
    table = pd.read_parquet(out / "trials.parquet").set_index("number")
    retry = table.loc[queued.index[0]]
    assert retry["state"] == "complete"
    for p in spec.params:  # the cut trial ran again with its own parameters
        assert retry[p.name] == cut_trial[p.name].iloc[0]


@pytest.mark.parametrize(
    ("change", "named"),
    [
        (
            ('"balance.dcm_damping" = { low = 0.5', '"balance.dcm_dampin" = { low = 0.5'),
            "balance.dcm_dampin",
        ),
        (
            ("high = 2.0, log = true", "high = 9.0, log = true"),
            "params.balance.dcm_damping.high = 9.0",
        ),
        (('metric = "survived"', 'metric = "survival"'), "'survival' names no metric"),
        (('"balance.step_excess[0]"', '"balance.step_excess[2]"'), "balance.step_excess"),
        (('"off", "offset"]', '"off", "sideways"]'), "'sideways' is not allowed"),
    ],
)
def test_bad_spec_exits_2_before_any_trial_naming_the_key(tmp_path, capsys, change, named):
    text = SPEC.format(sampler="tpe", parallel=1).replace(*change)
    assert text != SPEC.format(sampler="tpe", parallel=1)
    out = tmp_path / "study"
    assert main(["tune", str(_spec_file(tmp_path, text=text)), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and named in err and "Traceback" not in err
    assert not out.exists()  # no study, no trial


@pytest.mark.parametrize(
    ("sampler", "objectives", "kind"),
    [
        ("tpe", 1, "TPESampler"),
        ("cmaes", 1, "CmaEsSampler"),
        ("random", 1, "RandomSampler"),
        ("nsga2", 2, "NSGAIISampler"),
        ("tpe", 2, "TPESampler"),
    ],
)
def test_study_opens_with_each_sampler_and_refuses_another_spec(tmp_path, sampler, objectives,
                                                                 kind):  # fmt: skip
    from zmpwalk.tune.study import open_study

    text = SPEC.format(sampler=sampler, parallel=1) + (TRACKING if objectives > 1 else "")
    if sampler == "cmaes":  # CMA-ES takes no constraints
        block = '[[constraints]]\nname = "steady_falls"\nbatch = "steady"\nmetric = "fell"\n'
        assert block in text
        text = text.replace(block, "").replace('stat = "sum"\nmax = 0\n', "")
    spec = load_tune_spec(_spec_file(tmp_path, text=text))
    study = open_study(spec, tmp_path / "study")
    assert type(study.sampler).__name__ == kind
    assert [d.name.lower() for d in study.directions] == (["maximize", "minimize"][:objectives])
    waiting = study.get_trials()  # trial 0 queued: the base configuration
    assert len(waiting) == 1 and waiting[0].state.name == "WAITING"
    assert waiting[0].system_attrs["fixed_params"]["balance.dcm_damping"] == 1.0
    other = load_tune_spec(_spec_file(tmp_path, text=text.replace("high = 0.04", "high = 0.05")))
    with pytest.raises(ValueError, match="holds a study of another spec"):
        open_study(other, tmp_path / "study")
