"""Running a tuning study: Optuna trials, each a batch of walks on a Dask cluster (docs/tuning.md).

:func:`run_tune` opens (or continues) the study kept in ``DIR/study.journal`` (Optuna's
:class:`~optuna.storages.JournalStorage` on a file), asks Optuna for the trials still missing,
runs each trial's walks as tasks on the cluster of ``zmpwalk sweep``
(:mod:`zmpwalk.campaign.runner`: a LocalCluster of single-threaded worker processes, or an
existing scheduler) and tells Optuna the trial's objectives and constraint values. Every walk's
row is kept in ``DIR/walks.parquet`` (:class:`~zmpwalk.campaign.store.ResultStore`, keyed by the
run key, which covers the whole configuration), so a trial that is run again (after an
interruption) runs only the walks it does not have yet.

Pruning (one objective, ``study.pruner = "median"``): after each ``study.prune_at`` fraction of
the objective's batch (in batch order: the first walks of the batch, whatever finished first),
the trial reports the objective over those walks and Optuna's median pruner stops it when it is
worse than the median of earlier trials at the same point.

Ctrl-C or SIGTERM: the trials still running are marked failed and queued again with the same
parameters (``retry_of``), every finished trial and walk is kept; the same command continues.
A trial left running by a killed process is handled the same way by the next run.
"""

from __future__ import annotations

import math
import sys
import time
import uuid
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

from zmpwalk.campaign.spec import RunSpec
from zmpwalk.campaign.store import ResultStore
from zmpwalk.campaign.values import SpecError
from zmpwalk.config import ConfigError, config_from_mapping
from zmpwalk.engine.harness import Interrupted, interrupts_handled, signals_deferred
from zmpwalk.tune.objectives import aggregate, metric_values
from zmpwalk.tune.spec import TuneSpec

__all__ = ["TuneOutcome", "run_tune", "open_study", "score", "finished_trials", "STUDY_NAME",
           "JOURNAL_NAME", "WALKS_NAME"]  # fmt: skip

STUDY_NAME = "zmpwalk-tune"
JOURNAL_NAME = "study.journal"
WALKS_NAME = "walks.parquet"
COMPACT_EVERY = 200


@dataclass
class TuneOutcome:
    """What a run of the study did."""

    target: int  # trials the study should have
    done_before: int
    ran: int = 0  # trials finished now (complete, pruned or failed)
    complete: int = 0
    pruned: int = 0
    failed: int = 0
    walks_run: int = 0
    walks_reused: int = 0
    wall_s: float = 0.0
    interrupted: bool = False
    exit_code: int = 0
    out_dir: Path = field(default_factory=Path)


def _optuna():
    import logging

    import optuna

    optuna.logging.set_verbosity(logging.WARNING)
    return optuna


def _sampler(spec: TuneSpec, offset: int):
    """A fresh sampler; its seed moves on with the trials already in the study (a resumed
    study's random start-up trials are not those of the first run again)."""
    optuna = _optuna()
    seed = spec.seed + offset
    if spec.sampler == "tpe":  # constraints: Trial.set_constraint, which the samplers read
        return optuna.samplers.TPESampler(seed=seed, multivariate=True,
                                          n_startup_trials=spec.startup_trials,
                                          constant_liar=spec.parallel > 1)  # fmt: skip
    if spec.sampler == "nsga2":
        return optuna.samplers.NSGAIISampler(seed=seed)
    if spec.sampler == "cmaes":
        return optuna.samplers.CmaEsSampler(seed=seed, n_startup_trials=spec.startup_trials,
                                            warn_independent_sampling=False)  # fmt: skip
    return optuna.samplers.RandomSampler(seed=seed)


def _pruner(spec: TuneSpec):
    optuna = _optuna()
    if spec.pruner == "median" and not spec.multi:
        return optuna.pruners.MedianPruner(n_startup_trials=spec.startup_trials)
    return optuna.pruners.NopPruner()


def open_study(spec: TuneSpec, out: Path, *, create: bool = True):
    """The study in ``out/study.journal`` (created when missing and ``create``)."""
    optuna = _optuna()
    from optuna.storages.journal import JournalFileBackend, JournalStorage

    journal = out / JOURNAL_NAME
    if not create and not journal.exists():
        return None
    out.mkdir(parents=True, exist_ok=True)
    storage = JournalStorage(JournalFileBackend(str(journal)))
    names = [s.study_name for s in storage.get_all_studies()]
    offset = 0
    if STUDY_NAME in names:
        offset = len(storage.get_all_trials(storage.get_study_id_from_name(STUDY_NAME)))
    study = optuna.create_study(
        study_name=STUDY_NAME, storage=storage, sampler=_sampler(spec, offset),
        pruner=_pruner(spec), directions=[o.direction for o in spec.objectives],
        load_if_exists=True,
    )  # fmt: skip
    fingerprint = study.user_attrs.get("spec_fingerprint")
    if fingerprint is None:
        study.set_user_attr("spec_fingerprint", spec.fingerprint())
        study.set_user_attr("objectives", [o.name for o in spec.objectives])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # experimental in Optuna
            study.set_metric_names([o.name for o in spec.objectives])
        defaults = spec.defaults()
        if spec.enqueue_defaults and defaults is not None:  # trial 0: the base configuration
            study.enqueue_trial(defaults, user_attrs={"base_configuration": True})
    elif fingerprint != spec.fingerprint():
        raise ValueError(
            f"--out {out}: holds a study of another spec (other parameters, objectives, "
            "constraints, search walks or sampler); use another --out or the spec it was run with"
        )
    return study


def finished_trials(study) -> dict[str, int]:
    """Counts of the study's trials by outcome; ``done`` = those that count towards --trials
    (complete, pruned, and failed for a reason of their own, not interrupted)."""
    from optuna.trial import TrialState

    counts = {"complete": 0, "pruned": 0, "failed": 0, "interrupted": 0, "waiting": 0,
              "running": 0}  # fmt: skip
    for t in study.get_trials(deepcopy=False):
        if t.state == TrialState.COMPLETE:
            counts["complete"] += 1
        elif t.state == TrialState.PRUNED:
            counts["pruned"] += 1
        elif t.state == TrialState.FAIL:
            counts["failed" if "failure" in t.user_attrs else "interrupted"] += 1
        elif t.state == TrialState.WAITING:
            counts["waiting"] += 1
        else:
            counts["running"] += 1
    counts["done"] = counts["complete"] + counts["pruned"] + counts["failed"]
    return counts


def _requeue_stale(study) -> int:
    """Trials left RUNNING by a process that was killed: failed, and queued again."""
    from optuna.trial import TrialState

    stale = study.get_trials(deepcopy=False, states=(TrialState.RUNNING,))
    for t in stale:
        with signals_deferred():
            study.tell(t.number, state=TrialState.FAIL, skip_if_finished=True)
            study.enqueue_trial(dict(t.params), user_attrs={"retry_of": t.number})
    return len(stale)


def _batch_rows(spec: TuneSpec, rows_by_batch: dict[str, list[dict]], batch: str | None):
    if batch is not None:
        return rows_by_batch.get(batch, [])
    return [r for name in spec.search for r in rows_by_batch.get(name, [])]


def score(spec: TuneSpec, rows_by_batch: dict[str, list[dict]]):
    """``(objective values, constraint violations, constraint values)`` of walk rows by batch;
    an objective without a value (no walk had the metric) is ``None``."""
    values = [aggregate(_batch_rows(spec, rows_by_batch, o.batch), o.metric, o.stat)
              for o in spec.objectives]  # fmt: skip
    raw = [aggregate(_batch_rows(spec, rows_by_batch, c.batch), c.metric, c.stat)
           for c in spec.constraints]  # fmt: skip
    violations = [math.inf if v is None else c.violation(v)
                  for c, v in zip(spec.constraints, raw, strict=True)]  # fmt: skip
    return values, violations, raw


def _batch_stats(rows_by_batch: dict[str, list[dict]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for name, rows in rows_by_batch.items():
        out[f"walks_{name}"] = len(rows)
        out[f"survival_{name}"] = (float(metric_values(rows, "survived").mean())
                                   if rows else None)  # fmt: skip
    return out


@dataclass
class _Running:
    """A trial in flight: its walks in batch order and the rows it has so far."""

    trial: Any
    params: dict
    runs: list[tuple[str, RunSpec]]
    rows: dict[int, dict] = field(default_factory=dict)
    futures: dict[str, Any] = field(default_factory=dict)  # future key -> future
    checks: list[int] = field(default_factory=list)  # walks of the objective batch to report at
    walks_run: int = 0
    t0: float = field(default_factory=time.perf_counter)

    def rows_by_batch(self) -> dict[str, list[dict]]:
        out: dict[str, list[dict]] = {}
        for i, (batch, _) in enumerate(self.runs):
            out.setdefault(batch, [])
            if i in self.rows:
                out[batch].append(self.rows[i])
        return out


class _Tuner:
    def __init__(self, spec: TuneSpec, study, store: ResultStore, client, outcome: TuneOutcome,
                 bar, stream: TextIO, on_trial=None):  # fmt: skip
        self.spec, self.study, self.store, self.client = spec, study, store, client
        self.outcome, self.bar, self.stream, self.on_trial = outcome, bar, stream, on_trial
        self.cache: dict[str, dict] = {}
        table = store.read()
        if not table.empty:
            ok = table[table["error"].isna()]
            for row in ok.astype(object).where(ok.notna(), None).to_dict("records"):
                self.cache[row["run_key"]] = row
        self.inflight: dict[int, _Running] = {}
        self.owner: dict[str, tuple[int, int]] = {}  # future key -> (trial number, run index)
        self.token = uuid.uuid4().hex[:8]
        self.best: tuple[float, int] | None = None
        self._init_best()

    # -- bookkeeping -------------------------------------------------------------------------
    def _init_best(self) -> None:
        from optuna.trial import TrialState

        for t in self.study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)):
            self._consider(t.values, t.user_attrs.get("constraints", []), t.number)

    def _consider(self, values, violations, number: int) -> None:
        if self.spec.multi or any(v > 0 for v in violations):
            return
        sign = 1.0 if self.spec.objectives[0].direction == "maximize" else -1.0
        if self.best is None or sign * values[0] > sign * self.best[0]:
            self.best = (values[0], number)

    def _postfix(self) -> None:
        o = self.outcome
        best = "-" if self.best is None else f"{self.best[0]:.4g} (#{self.best[1]})"
        if self.spec.multi:
            best = "Pareto front"
        self.bar.set_postfix_str(f"best {best}, pruned {o.pruned}, failed {o.failed}, "
                                 f"walks {o.walks_run}", refresh=False)  # fmt: skip

    def _finish(self, running: _Running, state: str, values=None, violations=None,
                failure: str | None = None) -> None:  # fmt: skip
        from optuna.trial import TrialState

        trial = running.trial
        rows_by_batch = running.rows_by_batch()
        with signals_deferred():
            attrs = _batch_stats(rows_by_batch)
            attrs.update(walks=len(running.rows), walks_run=running.walks_run,
                         wall_s=round(time.perf_counter() - running.t0, 3))  # fmt: skip
            if violations is None and self.spec.constraints:
                _, violations, _ = score(self.spec, rows_by_batch)
                violations = [v if math.isfinite(v) else 0.0 for v in violations]
            if violations is not None:
                attrs["constraints"] = [float(v) for v in violations]
                for c, v in zip(self.spec.constraints, attrs["constraints"], strict=True):
                    trial.set_constraint(c.name, v)
            if failure is not None:
                attrs["failure"] = failure
            for key, value in attrs.items():
                trial.set_user_attr(key, value)
            if state == "complete":
                self.study.tell(trial, values)
                self.outcome.complete += 1
                self._consider(values, violations or [], trial.number)
            elif state == "pruned":
                self.study.tell(trial, state=TrialState.PRUNED)
                self.outcome.pruned += 1
            else:
                self.study.tell(trial, state=TrialState.FAIL)
                self.outcome.failed += 1
        self.outcome.ran += 1
        self.inflight.pop(trial.number, None)
        for key, future in running.futures.items():
            self.owner.pop(key, None)
            if future.status == "pending":
                future.cancel()
        self._postfix()
        self.bar.update(1)
        if self.on_trial is not None:
            self.on_trial(trial.number, state)

    # -- one trial ---------------------------------------------------------------------------
    def _suggest(self, trial) -> dict:
        params = {}
        for p in self.spec.params:
            if p.kind == "categorical":
                params[p.name] = trial.suggest_categorical(p.name, list(p.choices))
            elif p.kind == "int":
                params[p.name] = trial.suggest_int(p.name, int(p.low), int(p.high),
                                                   step=int(p.step or 1), log=p.log)  # fmt: skip
            else:
                params[p.name] = trial.suggest_float(p.name, p.low, p.high, step=p.step,
                                                     log=p.log)  # fmt: skip
        return params

    def start(self) -> None:
        from zmpwalk.campaign.task import run_task

        with signals_deferred():
            trial = self.study.ask()
        params = self._suggest(trial)
        running = _Running(trial, params, [])
        try:
            cfg = config_from_mapping(self.spec.config_mapping(params))
            batches = self.spec.batches(cfg, "search")
        except (ConfigError, SpecError) as exc:
            self.inflight[trial.number] = running
            self._finish(running, "failed", failure=f"configuration: {exc}")
            return
        order = list(batches)
        first = self.spec.objectives[0].batch
        if first is not None:  # the objective's walks first: pruning looks at them
            order.remove(first)
            order.insert(0, first)
        running.runs = [(name, run) for name in order for run in batches[name].runs]
        n_obj = sum(1 for b, _ in running.runs if first is None or b == first)
        if self.spec.pruner == "median" and not self.spec.multi:
            running.checks = sorted({max(1, math.ceil(f * n_obj)) for f in self.spec.prune_at})
        self.inflight[trial.number] = running
        for i, (_, run) in enumerate(running.runs):
            if run.key in self.cache:
                running.rows[i] = self.cache[run.key]
                self.outcome.walks_reused += 1
                continue
            key = f"zmpwalk-tune-{trial.number}-{i}-{run.key}-{self.token}"
            future = self.client.submit(run_task, run.task(), key=key, pure=False)
            running.futures[future.key] = future
            self.owner[future.key] = (trial.number, i)
            self.ac.add(future)
        self._progress(running)

    def _progress(self, running: _Running) -> None:
        """After a new row: prune, or finish when every walk has its row."""
        if len(running.rows) == len(running.runs):
            values, violations, _ = score(self.spec, running.rows_by_batch())
            if any(v is None for v in values):
                names = [o.name for o, v in zip(self.spec.objectives, values, strict=True)
                         if v is None]  # fmt: skip
                self._finish(
                    running,
                    "failed",
                    violations=violations,
                    failure=f"no walk gave a value for {', '.join(names)}",
                )
            else:
                self._finish(running, "complete", values=values, violations=violations)
            return
        if not running.checks:
            return
        objective = self.spec.objectives[0]
        idx = [i for i, (b, _) in enumerate(running.runs)
               if objective.batch is None or b == objective.batch]  # fmt: skip
        while running.checks:
            n = running.checks[0]
            prefix = idx[:n]
            if not all(i in running.rows for i in prefix):
                return
            running.checks.pop(0)
            value = aggregate([running.rows[i] for i in prefix], objective.metric, objective.stat)
            if value is None:
                continue
            with signals_deferred():
                running.trial.report(value, step=n)
                prune = running.trial.should_prune()
            if prune:
                self._finish(running, "pruned")
                return

    def on_result(self, future) -> None:
        from zmpwalk.campaign.runner import failed_row

        where = self.owner.pop(future.key, None)
        if where is None:  # a walk of a pruned or finished trial, cancelled
            future.release()
            return
        number, i = where
        running = self.inflight[number]
        run = running.runs[i][1]
        if future.status == "finished":
            row = future.result()
        else:  # e.g. KilledWorker
            try:
                error = future.exception() or RuntimeError(f"task {future.status}")
            except Exception as exc:  # noqa: BLE001 - e.g. CancelledError
                error = exc
            row = failed_row(run, error)
        running.futures.pop(future.key, None)
        future.release()
        with signals_deferred():
            self.store.append([row])
        if self.store.parts_since_compaction >= COMPACT_EVERY:
            with signals_deferred():
                self.store.compact()
        self.outcome.walks_run += 1
        running.walks_run += 1
        if row.get("error") is None:
            self.cache[run.key] = row
        running.rows[i] = row
        self._progress(running)
        self._postfix()
        self.bar.refresh()

    def run(self, remaining: int) -> None:
        from distributed import as_completed

        self.ac = as_completed([])
        started = 0
        while True:
            while len(self.inflight) < self.spec.parallel and started < remaining:
                started += 1
                self.start()
            if not self.inflight:
                break
            self.on_result(next(self.ac))

    def interrupt(self) -> None:
        """Stop: the trials in flight failed and queued again; their walks cancelled."""
        from optuna.trial import TrialState

        for number, running in list(self.inflight.items()):
            with signals_deferred():
                running.trial.set_user_attr("interrupted", True)
                self.study.tell(running.trial, state=TrialState.FAIL, skip_if_finished=True)
                self.study.enqueue_trial(running.params, user_attrs={"retry_of": number})
            for future in running.futures.values():
                future.cancel()
            self.inflight.pop(number)


def run_tune(
    spec: TuneSpec,
    out_dir: str | Path,
    *,
    trials: int | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    stream: TextIO | None = None,
    proof: bool = True,
    on_trial=None,
) -> TuneOutcome:
    """Run the trials of ``spec`` missing from ``out_dir``'s study, then its report.

    Args:
        trials: how many finished trials the study should have (default ``study.trials``).
        workers: local worker processes (default: one per core); scheduler: an existing Dask
            scheduler's address instead.
        proof: re-run the best configuration and the base one on the proof walks (the report).
        on_trial: called with ``(trial number, state)`` after each trial (tests).
    """
    from tqdm import tqdm

    from zmpwalk.campaign.runner import Cluster
    from zmpwalk.tune.report import write_report

    stream = sys.stderr if stream is None else stream
    if workers is not None and (isinstance(workers, bool) or workers < 1):
        raise ValueError(f"--workers must be an integer >= 1, got {workers!r}")
    target = spec.trials if trials is None else trials
    if isinstance(target, bool) or not isinstance(target, int) or target < 1:
        raise ValueError(f"--trials must be an integer >= 1, got {target!r}")
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out}: exists and is not a folder")
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    cluster = None
    with interrupts_handled():
        study = open_study(spec, out)
        outcome = TuneOutcome(target, 0, out_dir=out)
        try:
            stale = _requeue_stale(study)
            counts = finished_trials(study)
            outcome.done_before = counts["done"]
            remaining = max(0, target - counts["done"])
            walks = sum(len(b.runs) for b in spec.search_runs.values())
            note = f" ({stale} left running before: queued again)" if stale else ""
            print(f"tune: {target} trials asked, {counts['done']} already in {out / JOURNAL_NAME}, "
                  f"{remaining} to run{note}; {walks} walks per trial", file=stream)  # fmt: skip
            if remaining or proof:
                cluster = Cluster(workers, scheduler, stream)
                kind = f"scheduler {scheduler}" if scheduler else "a local Dask cluster"
                print(f"tune: {cluster.n_workers} worker(s) on {kind}", file=stream)
            if remaining:
                bar = tqdm(total=remaining, desc="tune", unit="trial", file=stream,
                           disable=not progress, dynamic_ncols=True, smoothing=0.1)  # fmt: skip
                store = ResultStore(out / WALKS_NAME)
                tuner = _Tuner(spec, study, store, cluster.client, outcome, bar, stream, on_trial)
                try:
                    tuner.run(remaining)
                except KeyboardInterrupt:
                    tuner.interrupt()
                    raise
                finally:
                    bar.close()
                    with signals_deferred():
                        store.compact()
            address = None
            if cluster is not None:
                address = scheduler or cluster.cluster.scheduler_address
            files = write_report(spec, out, study, scheduler=address if proof else None,
                                 stream=stream, progress=progress, outcome=outcome)  # fmt: skip
            if files.get("interrupted"):
                raise Interrupted()
        except KeyboardInterrupt as exc:
            outcome.interrupted = True
            outcome.exit_code = exc.exit_code if isinstance(exc, Interrupted) else 130
            from zmpwalk.tune.report import write_trials

            write_trials(spec, study, out)
        finally:
            if cluster is not None:
                cluster.close()
            outcome.wall_s = time.perf_counter() - t0
    return outcome
