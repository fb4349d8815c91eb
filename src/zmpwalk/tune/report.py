"""The report of a tuning study, written into its folder (docs/tuning.md):

- ``trials.parquet`` (:func:`trials_table`): one row per trial: number, state, objective
  values, parameters, constraint values, walks, wall time, why it failed;
- ``best.toml``: the chosen configuration (every key that differs from zmpwalk's defaults, the
  base configuration's included), loadable with ``--config``;
- ``history.png``, ``importances.png`` and, for several objectives, ``pareto_front.png``
  (Optuna's matplotlib plots);
- ``proof/best/<batch>/`` and ``proof/defaults/<batch>/``: the held-out walks of every batch
  run with the chosen configuration and with the base one, each a ``zmpwalk sweep`` folder
  (``results.parquet``, ``summary.json``);
- ``summary.json``: the study, the chosen trial, parameter importances, and the proof side by
  side (objectives, constraints, survival per batch, walks gained and lost).

The chosen trial: among the complete trials that meet every constraint, the best one (one
objective); with several, the point of the Pareto front best on ``study.choose`` (ties: the
other objectives in turn).
"""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path
from typing import Any, TextIO

import pandas as pd

from zmpwalk import __version__
from zmpwalk.config import Config, config_from_mapping, config_to_mapping
from zmpwalk.tune.spec import TuneSpec
from zmpwalk.tune.study import finished_trials, score

__all__ = ["trials_table", "write_trials", "choose_best", "write_best", "write_report",
           "TRIALS_NAME", "BEST_NAME", "SUMMARY_NAME"]  # fmt: skip

TRIALS_NAME = "trials.parquet"
BEST_NAME = "best.toml"
SUMMARY_NAME = "summary.json"


def _feasible(trial) -> bool:
    return all(v <= 0 for v in trial.user_attrs.get("constraints", []))


def trials_table(spec: TuneSpec, study) -> pd.DataFrame:
    """One row per trial of the study (see the module docstring)."""
    rows = []
    for t in study.get_trials(deepcopy=False):
        row: dict[str, Any] = {"number": t.number, "state": t.state.name.lower()}
        for i, o in enumerate(spec.objectives):
            row[o.name] = None if t.values is None else float(t.values[i])
        for p in spec.params:
            row[p.name] = t.params.get(p.name)
        cons = t.user_attrs.get("constraints")
        for i, c in enumerate(spec.constraints):
            row[f"constraint.{c.name}"] = None if not cons else float(cons[i])
        row["feasible"] = _feasible(t) if t.state.name == "COMPLETE" else None
        for key in sorted(t.user_attrs):
            if key.startswith(("walks", "survival_")) or key == "wall_s":
                row[key] = t.user_attrs[key]
        row["last_step"] = t.last_step
        row["failure"] = t.user_attrs.get("failure")
        row["retry_of"] = t.user_attrs.get("retry_of")
        row["interrupted"] = bool(t.user_attrs.get("interrupted", False))
        row["base_configuration"] = bool(t.user_attrs.get("base_configuration", False))
        row["datetime_start"] = t.datetime_start
        row["datetime_complete"] = t.datetime_complete
        rows.append(row)
    frame = pd.DataFrame(rows)
    for p in spec.params:  # one type per column (a categorical of mixed kinds as text)
        if p.kind == "categorical" and p.name in frame:
            frame[p.name] = frame[p.name].map(lambda v: None if v is None else json.dumps(v)
                                              if not isinstance(v, str) else v)  # fmt: skip
    return frame


def write_trials(spec: TuneSpec, study, out: Path) -> Path:
    path = out / TRIALS_NAME
    tmp = out / f".{TRIALS_NAME}.tmp"
    trials_table(spec, study).to_parquet(tmp, index=False)
    tmp.replace(path)
    return path


def choose_best(spec: TuneSpec, study):
    """The chosen trial (module docstring), or ``None`` when no complete trial is feasible."""
    from optuna.trial import TrialState

    trials = [t for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
              if _feasible(t)]  # fmt: skip
    if not trials:
        return None
    signs = [1.0 if o.direction == "minimize" else -1.0 for o in spec.objectives]

    def key(t):
        return tuple(s * v for s, v in zip(signs, t.values, strict=True))

    if not spec.multi:
        return min(trials, key=lambda t: (key(t), t.number))
    front = _pareto(trials, key)
    first = [o.name for o in spec.objectives].index(spec.choose)
    order = [first, *(i for i in range(len(signs)) if i != first)]
    return min(front, key=lambda t: (tuple(key(t)[i] for i in order), t.number))


def _pareto(trials, key):
    keys = {t.number: key(t) for t in trials}

    def dominated(a):
        ka = keys[a.number]
        return any(all(x <= y for x, y in zip(keys[b.number], ka, strict=True))
                   and keys[b.number] != ka for b in trials)  # fmt: skip

    return [t for t in trials if not dominated(t)]


def _diff(mapping: dict, defaults: dict) -> dict:
    return {section: {k: v for k, v in values.items() if defaults[section][k] != v}
            for section, values in mapping.items()
            if any(defaults[section][k] != v for k, v in values.items())}  # fmt: skip


def write_best(spec: TuneSpec, trial, out: Path) -> Path:
    """``best.toml``: the chosen trial's configuration, as keys that differ from the defaults."""
    import tomli_w

    mapping = config_to_mapping(config_from_mapping(spec.config_mapping(dict(trial.params))))
    data = _diff(mapping, config_to_mapping(Config()))
    values = ", ".join(f"{o.name} = {v:.6g}" for o, v in zip(spec.objectives, trial.values,
                                                                strict=True))  # fmt: skip
    head = (
        f"# zmpwalk tune: trial {trial.number} of the study in this folder ({values} on the "
        "search walks).\n# Load it with --config; summary.json has the held-out proof.\n"
    )
    path = out / BEST_NAME
    path.write_text(head + tomli_w.dumps(data))
    return path


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(ax, path: Path) -> None:
    plt = _pyplot()
    fig = ax.figure if hasattr(ax, "figure") else ax.flat[0].figure
    fig.set_size_inches(max(fig.get_size_inches()[0], 8), max(fig.get_size_inches()[1], 5))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_plots(spec: TuneSpec, study, out: Path) -> tuple[list[str], dict[str, str]]:
    """The PNG plots; returns ``(files written, {plot: why it was left out})``."""
    import optuna
    from optuna.visualization import matplotlib as ovm

    _pyplot()
    files: list[str] = []
    skipped: dict[str, str] = {}
    i = [o.name for o in spec.objectives].index(spec.choose)
    target = (lambda t: t.values[i]) if spec.multi else None
    complete = [t for t in study.get_trials(deepcopy=False)
                if t.state == optuna.trial.TrialState.COMPLETE]  # fmt: skip
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        plots = {"history.png": lambda: ovm.plot_optimization_history(
                     study, target=target, target_name=spec.choose),
                 "importances.png": lambda: ovm.plot_param_importances(
                     study, target=target, target_name=spec.choose)}  # fmt: skip
        if spec.multi and len(spec.objectives) <= 3:
            plots["pareto_front.png"] = lambda: ovm.plot_pareto_front(
                study, target_names=[o.name for o in spec.objectives]
            )
        elif spec.multi:
            skipped["pareto_front.png"] = "more than 3 objectives"
        else:
            skipped["pareto_front.png"] = "one objective: no Pareto front"
        for name, make in plots.items():
            if name == "importances.png" and (len(complete) < 2 or len(spec.params) < 2):
                skipped[name] = "needs 2 complete trials and 2 parameters"
                continue
            if not complete:
                skipped[name] = "no complete trial"
                continue
            try:
                _save(make(), out / name)
                files.append(name)
            except (ValueError, RuntimeError) as exc:  # e.g. no variation to rank importances
                skipped[name] = str(exc)
    return files, skipped


def _importances(spec: TuneSpec, study) -> dict[str, float] | None:
    import optuna

    i = [o.name for o in spec.objectives].index(spec.choose)
    target = (lambda t: t.values[i]) if spec.multi else None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            imp = optuna.importance.get_param_importances(study, target=target, normalize=True)
    except (ValueError, RuntimeError):
        return None
    return {k: round(float(v), 4) for k, v in imp.items()}


def _proof_side(spec: TuneSpec, mapping: dict, out: Path, scheduler: str, stream: TextIO,
                progress: bool) -> tuple[dict, dict[str, list[dict]], bool]:  # fmt: skip
    """Run every proof batch on ``mapping`` as a sweep in ``out/<batch>``; its scores."""
    from zmpwalk.campaign.report import results_frame, summarize
    from zmpwalk.campaign.runner import run_sweep
    from zmpwalk.campaign.store import read_results

    cfg = config_from_mapping(mapping)
    rows_by_batch: dict[str, list[dict]] = {}
    batches = {}
    for name, batch in spec.batches(cfg, "proof").items():
        folder = out / name
        outcome = run_sweep(batch, folder, scheduler=scheduler, progress=progress, stream=stream)
        if outcome.interrupted:
            return {}, {}, True
        # the sweep's summary.json (its polar maps need a grid of pushes, not random samples)
        summary = summarize(results_frame(batch, folder), batch)
        (folder / "summary.json").write_text(json.dumps(summary, indent=1, allow_nan=False) + "\n")
        table = read_results(folder)
        by_key = {r["run_key"]: r for r in
                  table.astype(object).where(table.notna(), None).to_dict("records")}  # fmt: skip
        rows = [by_key[r.key] for r in batch.runs if r.key in by_key]
        rows_by_batch[name] = rows
        batches[name] = {
            "walks": len(rows), "fell": int(sum(1 for r in rows if r.get("fell") is not False)),
            "survival_rate": summary.get("survival_rate"),
            "zmp_rmse_m_x_median": (summary.get("zmp_rmse_m_x") or {}).get("median"),
            "zmp_rmse_m_y_median": (summary.get("zmp_rmse_m_y") or {}).get("median"),
            "mean_speed_mps_median": (summary.get("mean_speed_mps") or {}).get("median"),
            "folder": str(folder.relative_to(out.parent.parent)),
        }  # fmt: skip
    values, violations, raw = score(spec, rows_by_batch)
    side = {
        "objectives": {o.name: v for o, v in zip(spec.objectives, values, strict=True)},
        "constraints": {c.name: {"value": v, "bound": c.bound_text(), "met": viol <= 0}
                        for c, v, viol in zip(spec.constraints, raw, violations, strict=True)},
        "batches": batches,
    }  # fmt: skip
    return side, rows_by_batch, False


def _paired(best: dict[str, list[dict]], base: dict[str, list[dict]]) -> dict[str, dict]:
    """Per batch: walks the chosen configuration stood and the base one fell, and the reverse
    (the i-th proof walk of a batch is the same walk on both sides)."""
    from zmpwalk.tune.objectives import metric_values

    out = {}
    for name in best:
        a, b = metric_values(best[name], "survived"), metric_values(base.get(name, []), "survived")
        n = min(len(a), len(b))
        out[name] = {"gained": int(((a[:n] == 1) & (b[:n] == 0)).sum()),
                     "lost": int(((a[:n] == 0) & (b[:n] == 1)).sum())}  # fmt: skip
    return out


def _clean(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    return value


def write_report(spec: TuneSpec, out: Path, study, *, scheduler: str | None, stream: TextIO,
                 progress: bool = True, outcome=None) -> dict[str, Any]:  # fmt: skip
    """Every file of the module docstring; the proof only with a ``scheduler`` to run it on.
    Returns ``{"files": [...], "interrupted": bool}``."""
    write_trials(spec, study, out)
    files = [TRIALS_NAME]
    plots, skipped = write_plots(spec, study, out)
    files += plots
    best = choose_best(spec, study)
    counts = finished_trials(study)
    summary: dict[str, Any] = {
        "spec": None if spec.path is None else str(spec.path),
        "zmpwalk_version": __version__,
        "study": {"name": "zmpwalk-tune", "storage": "study.journal", "sampler": spec.sampler,
                  "pruner": spec.pruner, "prune_at": list(spec.prune_at), "seed": spec.seed,
                  "fingerprint": spec.fingerprint()},
        "trials": counts,
        "walks_per_trial": {n: len(b.runs) for n, b in spec.search_runs.items()},
        "params": [{"name": p.name, "kind": p.kind, "low": p.low, "high": p.high, "log": p.log,
                    "step": p.step, "choices": list(p.choices) or None,
                    "default": _default(spec, p)} for p in spec.params],
        "objectives": [{"name": o.name, "metric": o.metric, "stat": o.stat,
                        "direction": o.direction, "batch": o.batch} for o in spec.objectives],
        "constraints": [{"name": c.name, "metric": c.metric, "stat": c.stat, "batch": c.batch,
                         "bound": c.bound_text()} for c in spec.constraints],
        "importances": _importances(spec, study),
        "plots": plots, "plots_skipped": skipped, "best": None, "proof": None,
    }  # fmt: skip
    if outcome is not None:
        summary["run"] = {"trials_ran": outcome.ran, "complete": outcome.complete,
                          "pruned": outcome.pruned, "failed": outcome.failed,
                          "walks_run": outcome.walks_run,
                          "walks_reused": outcome.walks_reused}  # fmt: skip
    if spec.multi:
        from optuna.trial import TrialState

        feasible = [t for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
                    if _feasible(t)]  # fmt: skip
        signs = [1.0 if o.direction == "minimize" else -1.0 for o in spec.objectives]
        front = _pareto(feasible, lambda t: tuple(s * v for s, v in zip(signs, t.values,
                                                                       strict=True)))  # fmt: skip
        summary["pareto_front"] = sorted(t.number for t in front)
    interrupted = False
    if best is not None:
        write_best(spec, best, out)
        files.append(BEST_NAME)
        summary["best"] = {
            "trial": best.number, "params": dict(best.params),
            "values": {o.name: v for o, v in zip(spec.objectives, best.values, strict=True)},
            "constraints": best.user_attrs.get("constraints", []),
            **{k: v for k, v in best.user_attrs.items() if k.startswith("survival_")},
        }  # fmt: skip
        if scheduler is not None:
            proof_dir = out / "proof"
            print(f"tune: proof: trial {best.number} and the base configuration on the held-out "
                  "walks", file=stream)  # fmt: skip
            chosen, rows_best, interrupted = _proof_side(
                spec,
                spec.config_mapping(dict(best.params)),
                proof_dir / "best",
                scheduler,
                stream,
                progress,
            )
            if not interrupted:
                base, rows_base, interrupted = _proof_side(
                    spec, spec.base, proof_dir / "defaults", scheduler, stream, progress
                )
            if not interrupted:
                summary["proof"] = {
                    "best": chosen,
                    "defaults": base,
                    "paired": _paired(rows_best, rows_base),
                }
    (out / SUMMARY_NAME).write_text(json.dumps(_clean(summary), indent=2, default=str) + "\n")
    files.append(SUMMARY_NAME)
    return {"files": files, "interrupted": interrupted, "summary": summary}


def _default(spec: TuneSpec, p) -> Any:
    value = spec.base[p.section][p.key]
    return value if p.index is None else value[p.index]
