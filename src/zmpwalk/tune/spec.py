"""Tuning specs: the keys to search, the walks each trial runs, what it is scored on.

The format (docs/tuning.md)::

    config = "base.toml"                 # optional, relative to the spec: the base configuration
    [study]
    trials = 100                         # default of --trials
    sampler = "tpe"                      # tpe | cmaes | nsga2 | random
    seed = 0
    [params]                             # config keys (an element of a list key: "key[i]")
    "balance.dcm_damping" = { low = 0.3, high = 3.0, log = true }
    "balance.step_excess[0]" = { low = 0.0, high = 0.05 }
    "balance.landing_replan" = { choices = ["off", "offset", "estimate"] }
    [[objectives]]
    name = "push_survival"
    batch = "pushed"
    metric = "survived"
    stat = "mean"
    direction = "maximize"
    [[constraints]]
    batch = "steady"
    metric = "fell"
    stat = "sum"
    max = 0
    [search.pushed]                      # a batch: axes, pushes, sampling as in zmpwalk sweep
    ...
    [proof.pushed]                       # held out: the same batch, with these tables merged on
    sampling = { mode = "random", samples = 60, seed = 1 }

:func:`load_tune_spec` checks everything before any trial: unknown keys, parameter ranges
against the configuration's own ranges (both ends, and every choice), metrics, batches (each
parsed as a sweep spec on the base configuration), search and proof sharing a walk.
"""

from __future__ import annotations

import copy
import dataclasses
import difflib
import hashlib
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from zmpwalk.campaign.spec import SweepSpec, parse_spec, read_spec_file
from zmpwalk.campaign.values import SpecError
from zmpwalk.config import Config, ConfigError, config_from_mapping, config_to_mapping
from zmpwalk.tune.objectives import DERIVED, METRICS, STATS

__all__ = ["Param", "Objective", "Constraint", "TuneSpec", "load_tune_spec", "parse_tune_spec",
           "SpecError"]  # fmt: skip

TOP_KEYS = ("config", "study", "params", "objectives", "constraints", "search", "proof")
STUDY_KEYS = ("trials", "sampler", "seed", "pruner", "prune_at", "startup_trials", "parallel",
              "choose", "enqueue_defaults")  # fmt: skip
SAMPLERS = ("tpe", "cmaes", "nsga2", "random")
PRUNERS = ("median", "none")
BATCH_KEYS = ("axes", "pushes", "sampling")
OBJECTIVE_KEYS = ("name", "batch", "metric", "stat", "direction")
CONSTRAINT_KEYS = ("name", "batch", "metric", "stat", "max", "min")
PARAM_KEYS = ("low", "high", "log", "step", "choices")
MAX_TRIALS = 100_000
_NAME = re.compile(r"^([a-z_]+)\.([a-z0-9_]+)(?:\[(\d+)\])?$")


@dataclass(frozen=True)
class Param:
    """One searched key: ``section.key`` or one element ``section.key[i]`` of a list key."""

    name: str
    section: str
    key: str
    index: int | None
    kind: str  # "float", "int" or "categorical"
    low: float | int | None = None
    high: float | int | None = None
    log: bool = False
    step: float | int | None = None
    choices: tuple = ()

    def distribution(self):
        from optuna.distributions import (
            CategoricalDistribution,
            FloatDistribution,
            IntDistribution,
        )

        if self.kind == "categorical":
            return CategoricalDistribution(list(self.choices))
        if self.kind == "int":
            return IntDistribution(int(self.low), int(self.high), log=self.log,
                                   step=int(self.step or 1))  # fmt: skip
        return FloatDistribution(float(self.low), float(self.high), log=self.log, step=self.step)

    def apply(self, data: dict, value: Any) -> None:
        """Set ``value`` in the nested configuration mapping ``data`` (in place)."""
        if self.index is None:
            data[self.section][self.key] = value
        else:
            values = list(data[self.section][self.key])
            values[self.index] = value
            data[self.section][self.key] = values


@dataclass(frozen=True)
class Objective:
    name: str
    metric: str
    stat: str
    direction: str  # "maximize" or "minimize"
    batch: str | None  # None: every search batch


@dataclass(frozen=True)
class Constraint:
    name: str
    metric: str
    stat: str
    batch: str | None
    max: float | None = None
    min: float | None = None

    def violation(self, value: float) -> float:
        """Optuna's convention: <= 0 is feasible."""
        if self.max is not None and self.min is not None:
            return max(value - self.max, self.min - value)
        if self.max is not None:
            return value - self.max
        return self.min - value

    def bound_text(self) -> str:
        parts = []
        if self.min is not None:
            parts.append(f">= {self.min:g}")
        if self.max is not None:
            parts.append(f"<= {self.max:g}")
        return " and ".join(parts)


@dataclass
class TuneSpec:
    """A parsed tuning spec (see the module docstring)."""

    path: Path | None
    base: dict[str, Any]  # the base configuration, resolved (defaults included)
    params: list[Param]
    objectives: list[Objective]
    constraints: list[Constraint]
    search: dict[str, dict]  # batch name -> its sweep-spec tables (axes, pushes, sampling)
    proof: dict[str, dict]
    trials: int = 50
    sampler: str = "tpe"
    seed: int = 0
    pruner: str = "median"
    prune_at: tuple[float, ...] = (0.5,)
    startup_trials: int = 10
    parallel: int = 1
    choose: str = ""
    enqueue_defaults: bool = True
    search_runs: dict[str, SweepSpec] = field(default_factory=dict)  # on the base configuration

    @property
    def multi(self) -> bool:
        return len(self.objectives) > 1

    def config_mapping(self, values: dict[str, Any]) -> dict[str, Any]:
        """The base configuration with the parameters' ``values`` (by name) set in."""
        data = copy.deepcopy(self.base)
        for p in self.params:
            if p.name in values:
                p.apply(data, values[p.name])
        return data

    def defaults(self) -> dict[str, Any] | None:
        """The base configuration's value of every parameter, or ``None`` when one of them is
        outside its searched range (then it cannot be a trial of the study)."""
        out = {}
        for p in self.params:
            value = self.base[p.section][p.key]
            value = value if p.index is None else value[p.index]
            if p.kind == "categorical":
                if value not in p.choices:
                    return None
            elif not p.low <= value <= p.high:
                return None
            out[p.name] = value
        return out

    def batches(self, config: Config, which: str = "search") -> dict[str, SweepSpec]:
        """The walks of every batch (``search`` or ``proof``) on ``config``."""
        tables = self.search if which == "search" else self.proof
        out = {}
        for name, data in tables.items():
            try:
                out[name] = parse_spec(data, config, self.path)
            except SpecError as exc:
                raise SpecError(f"{which}.{name}: {exc}") from None
        return out

    def fingerprint(self) -> str:
        """What makes two runs one study: base, parameters, objectives, constraints, the search
        walks and the sampler (not the trial count, not the proof)."""
        data = {
            "base": self.base, "params": [dataclasses.asdict(p) for p in self.params],
            "objectives": [dataclasses.asdict(o) for o in self.objectives],
            "constraints": [dataclasses.asdict(c) for c in self.constraints],
            "search": self.search, "sampler": self.sampler, "seed": self.seed,
            "pruner": self.pruner, "prune_at": list(self.prune_at),
        }  # fmt: skip
        text = json.dumps(data, sort_keys=True, default=str, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:16]


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _unknown(where: str, raw: dict, known: tuple) -> None:
    unknown = [k for k in raw if k not in known]
    if unknown:
        raise SpecError(f"unknown key {where}.{unknown[0]} (known keys of {where}: "
                        f"{', '.join(known)})")  # fmt: skip


def _table(where: str, raw: Any) -> dict:
    if not isinstance(raw, dict):
        raise SpecError(f"{where}: expected a table, got {raw!r}")
    return raw


def _check_config(base: dict, param: Param, value: Any, where: str) -> None:
    data = copy.deepcopy(base)
    param.apply(data, value)
    try:
        config_from_mapping(data)
    except ConfigError as exc:
        raise SpecError(f"{where} = {value!r}: {exc}") from None


def _param(name: str, raw: Any, base: dict) -> Param:
    where = f"params.{name}"
    m = _NAME.match(name)
    if not m:
        raise SpecError(f"params: {name!r} is not a config key (write \"section.key\" or "
                        "\"section.key[i]\" for an element of a list)")  # fmt: skip
    section, key, index = m.group(1), m.group(2), m.group(3)
    if section not in base:
        raise SpecError(f"params: unknown config section {section!r} in {name!r} (sections: "
                        f"{', '.join(base)})")  # fmt: skip
    if key not in base[section]:
        close = difflib.get_close_matches(key, list(base[section]), n=3)
        hint = f"; did you mean {', '.join(f'{section}.{c}' for c in close)}?" if close else ""
        raise SpecError(f"params: unknown config key {section}.{key}{hint} (zmpwalk config "
                        f"lists the keys of {section})")  # fmt: skip
    current = base[section][key]
    idx = None
    if isinstance(current, list):
        if index is None:
            raise SpecError(f"{where}: {section}.{key} is a list of {len(current)}; search one "
                            f"element, e.g. \"{section}.{key}[0]\"")  # fmt: skip
        idx = int(index)
        if idx >= len(current):
            raise SpecError(f"{where}: {section}.{key} has {len(current)} elements (index 0 to "
                            f"{len(current) - 1})")  # fmt: skip
        current = current[idx]
    elif index is not None:
        raise SpecError(f"{where}: {section}.{key} is not a list (no [index])")
    raw = _table(where, raw)
    _unknown(where, raw, PARAM_KEYS)
    if "choices" in raw:
        if set(raw) != {"choices"}:
            raise SpecError(f"{where}: choices stands alone (no low, high, log or step with it)")
        choices = raw["choices"]
        if not isinstance(choices, list) or not choices:
            raise SpecError(f"{where}: choices must be a non-empty list, got {choices!r}")
        if len({json.dumps(c) for c in choices}) != len(choices):
            raise SpecError(f"{where}: choices has a value twice")
        if any(not isinstance(c, (str, int, float, bool)) for c in choices):
            raise SpecError(f"{where}: choices must be strings, numbers or booleans")
        param = Param(name, section, key, idx, "categorical", choices=tuple(choices))
        for i, choice in enumerate(choices):
            _check_config(base, param, choice, f"{where}.choices[{i}]")
        return param
    if isinstance(current, bool) or isinstance(current, str):
        kind = "a boolean" if isinstance(current, bool) else "a string"
        raise SpecError(f"{where}: {section}.{key} is {kind}; search it with choices = [...]")
    if "low" not in raw or "high" not in raw:
        raise SpecError(f"{where}: give low and high (a range) or choices (a list)")
    low, high = raw["low"], raw["high"]
    for bound, v in (("low", low), ("high", high)):
        if not _is_number(v):
            raise SpecError(f"{where}: {bound} must be a finite number, got {v!r}")
    if not low < high:
        raise SpecError(f"{where}: low {low!r} must be < high {high!r}")
    log = raw.get("log", False)
    if not isinstance(log, bool):
        raise SpecError(f"{where}: log must be true or false, got {log!r}")
    if log and low <= 0:
        raise SpecError(f"{where}: a log-scaled range needs low > 0, got {low!r}")
    step = raw.get("step")
    if step is not None and (not _is_number(step) or step <= 0):
        raise SpecError(f"{where}: step must be a number > 0, got {step!r}")
    if step is not None and log:
        raise SpecError(f"{where}: step and log exclude each other")
    is_int = isinstance(current, int)
    if is_int and not all(isinstance(v, int) for v in (low, high, step or 1)):
        raise SpecError(f"{where}: {section}.{key} is an integer; low, high (and step) must be "
                        "integers")  # fmt: skip
    kind = "int" if is_int else "float"
    if kind == "float":
        low, high = float(low), float(high)
        step = None if step is None else float(step)
    param = Param(name, section, key, idx, kind, low, high, log, step)
    for bound, v in (("low", low), ("high", high)):
        _check_config(base, param, v, f"{where}.{bound}")
    return param


def _metric(where: str, raw: dict) -> tuple[str, str]:
    metric = raw.get("metric")
    if not isinstance(metric, str) or not metric:
        raise SpecError(f'{where}.metric: name a metric, e.g. "survived" or "zmp_rmse_m_y"')
    if metric not in METRICS and metric not in DERIVED:
        known = [*DERIVED, *METRICS]
        close = difflib.get_close_matches(metric, known, n=3)
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        raise SpecError(f"{where}.metric = {metric!r} names no metric of a walk{hint} "
                        "(docs/tuning.md lists them)")  # fmt: skip
    stat = raw.get("stat", "mean")
    if stat not in STATS:
        raise SpecError(f"{where}.stat = {stat!r} is not allowed (one of {', '.join(STATS)})")
    return metric, stat


def _batch_name(where: str, raw: dict, batches: dict) -> str | None:
    batch = raw.get("batch")
    if batch is not None and batch not in batches:
        raise SpecError(f"{where}.batch = {batch!r} is not a search batch (batches: "
                        f"{', '.join(batches)})")  # fmt: skip
    return batch


def _objectives(raw: Any, batches: dict) -> list[Objective]:
    if isinstance(raw, dict):
        raw = [raw]
    if not isinstance(raw, list) or not raw:
        raise SpecError("objectives: give at least one [[objectives]] table (metric, stat, "
                        "direction)")  # fmt: skip
    out = []
    for i, item in enumerate(raw):
        where = f"objectives[{i}]"
        item = _table(where, item)
        _unknown(where, item, OBJECTIVE_KEYS)
        metric, stat = _metric(where, item)
        direction = item.get("direction")
        if direction not in ("maximize", "minimize"):
            raise SpecError(f"{where}.direction = {direction!r} is not allowed (one of "
                            "'maximize', 'minimize')")  # fmt: skip
        batch = _batch_name(where, item, batches)
        name = item.get("name", f"{metric}_{stat}" + (f"_{batch}" if batch else ""))
        if not isinstance(name, str) or not re.match(r"^[A-Za-z0-9_.-]+$", name):
            raise SpecError(f"{where}.name = {name!r}: letters, digits, _ . - only")
        out.append(Objective(name, metric, stat, direction, batch))
    names = [o.name for o in out]
    if len(set(names)) != len(names):
        raise SpecError(f"objectives: two objectives are named {names[0]!r}; give each a name")
    return out


def _constraints(raw: Any, batches: dict) -> list[Constraint]:
    if isinstance(raw, dict):
        raw = [raw]
    if not isinstance(raw, list):
        raise SpecError(f"constraints: expected [[constraints]] tables, got {raw!r}")
    out = []
    for i, item in enumerate(raw):
        where = f"constraints[{i}]"
        item = _table(where, item)
        _unknown(where, item, CONSTRAINT_KEYS)
        metric, stat = _metric(where, item)
        lo, hi = item.get("min"), item.get("max")
        if lo is None and hi is None:
            raise SpecError(f"{where}: give max (value <= max) or min (value >= min)")
        for bound, v in (("min", lo), ("max", hi)):
            if v is not None and not _is_number(v):
                raise SpecError(f"{where}.{bound} must be a finite number, got {v!r}")
        batch = _batch_name(where, item, batches)
        name = item.get("name", f"{metric}_{stat}" + (f"_{batch}" if batch else ""))
        out.append(Constraint(str(name), metric, stat, batch,
                              None if hi is None else float(hi),
                              None if lo is None else float(lo)))  # fmt: skip
    return out


def _int(where: str, v: Any, low: int, high: int) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or not low <= v <= high:
        raise SpecError(f"{where} must be an integer from {low} to {high}, got {v!r}")
    return v


def _bool(where: str, v: Any) -> bool:
    if not isinstance(v, bool):
        raise SpecError(f"{where} must be true or false, got {v!r}")
    return v


def _batches(which: str, raw: Any) -> dict[str, dict]:
    raw = _table(which, raw)
    if not raw:
        raise SpecError(f"{which}: give at least one batch of walks, e.g. [{which}.pushed]")
    out = {}
    for name, data in raw.items():
        where = f"{which}.{name}"
        data = _table(where, data)
        _unknown(where, data, BATCH_KEYS)
        out[name] = data
    return out


def _merged(search: dict, proof: dict) -> dict:
    """A proof batch: the search batch's tables with the proof's entries merged on them."""
    out = {k: dict(v) if isinstance(v, dict) else v for k, v in search.items()}
    for key, table in proof.items():
        if isinstance(table, dict) and isinstance(out.get(key), dict):
            out[key].update(table)
        else:
            out[key] = table
    return out


def parse_tune_spec(data: dict, base: Config | None = None, path: Path | None = None) -> TuneSpec:
    """A tuning spec from its parsed TOML on ``base`` (default: the defaults); every check of
    the module docstring is made here. Raises :class:`SpecError` naming the key."""
    unknown = [k for k in data if k not in TOP_KEYS]
    if unknown:
        raise SpecError(f"unknown key {unknown[0]} (known keys of a tuning spec: "
                        f"{', '.join(TOP_KEYS)})")  # fmt: skip
    base_map = config_to_mapping(Config() if base is None else base)
    study = _table("study", data.get("study", {}))
    _unknown("study", study, STUDY_KEYS)
    raw_params = _table("params", data.get("params", {}))
    if not raw_params:
        raise SpecError("params: name at least one config key to search, e.g. "
                        "\"balance.dcm_damping\" = { low = 0.5, high = 2.0 }")  # fmt: skip
    params = [_param(name, raw, base_map) for name, raw in raw_params.items()]
    search = _batches("search", data.get("search", {}))
    raw_proof = _batches("proof", data.get("proof", {}))
    for name in raw_proof:
        if name not in search:
            raise SpecError(f"proof.{name}: no search batch of that name (search batches: "
                            f"{', '.join(search)})")  # fmt: skip
    missing = [n for n in search if n not in raw_proof]
    if missing:
        raise SpecError(f"proof.{missing[0]}: every search batch needs its held-out proof batch "
                        "(other seeds or push samples)")  # fmt: skip
    proof = {name: _merged(search[name], raw_proof[name]) for name in search}
    tuned = {p.name.split("[")[0] for p in params}
    for which, tables in (("search", search), ("proof", proof)):
        for name, table in tables.items():
            for axis in table.get("axes", {}) if isinstance(table.get("axes"), dict) else {}:
                if axis in tuned:
                    raise SpecError(f"{which}.{name}.axes.{axis}: a searched key cannot be an "
                                    "axis of the walks too")  # fmt: skip
    objectives = _objectives(data.get("objectives"), search)
    constraints = _constraints(data.get("constraints", []), search)
    multi = len(objectives) > 1
    sampler = study.get("sampler", "nsga2" if multi else "tpe")
    if sampler not in SAMPLERS:
        raise SpecError(f"study.sampler = {sampler!r} is not allowed (one of "
                        f"{', '.join(SAMPLERS)})")  # fmt: skip
    if sampler == "cmaes" and (multi or constraints):
        raise SpecError("study.sampler = 'cmaes' optimises one objective without constraints; "
                        "use 'tpe' or 'nsga2'")  # fmt: skip
    pruner = study.get("pruner", "median")
    if pruner not in PRUNERS:
        raise SpecError(f"study.pruner = {pruner!r} is not allowed (one of "
                        f"{', '.join(PRUNERS)})")  # fmt: skip
    prune_at = study.get("prune_at", [0.5])
    if (not isinstance(prune_at, list)
            or not all(_is_number(f) and 0 < f < 1 for f in prune_at)):  # fmt: skip
        raise SpecError(f"study.prune_at: a list of fractions of the batch in (0, 1), got "
                        f"{prune_at!r}")  # fmt: skip
    choose = study.get("choose", objectives[0].name)
    if choose not in [o.name for o in objectives]:
        raise SpecError(f"study.choose = {choose!r} names no objective (objectives: "
                        f"{', '.join(o.name for o in objectives)})")  # fmt: skip
    seed = study.get("seed", 0)
    _int("study.seed", seed, 0, 2**31 - 1)
    spec = TuneSpec(
        path=path, base=base_map, params=params, objectives=objectives,
        constraints=constraints, search=search, proof=proof,
        trials=_int("study.trials", study.get("trials", 50), 1, MAX_TRIALS),
        sampler=sampler, seed=seed, pruner="none" if multi else pruner,
        prune_at=tuple(sorted(float(f) for f in prune_at)),
        startup_trials=_int("study.startup_trials", study.get("startup_trials", 10), 0,
                            MAX_TRIALS),
        parallel=_int("study.parallel", study.get("parallel", 1), 1, 1000),
        choose=choose, enqueue_defaults=_bool("study.enqueue_defaults",
                                              study.get("enqueue_defaults", True)),
    )  # fmt: skip
    base_cfg = config_from_mapping(base_map)
    spec.search_runs = spec.batches(base_cfg, "search")
    proof_runs = spec.batches(base_cfg, "proof")
    for name, batch in spec.search_runs.items():
        if not batch.runs:
            raise SpecError(f"search.{name}: the batch has no walks")
        shared = {r.key for r in batch.runs} & {r.key for r in proof_runs[name].runs}
        if shared:
            raise SpecError(f"proof.{name}: {len(shared)} of its walks are also search walks; "
                            "held out means other seeds or push samples")  # fmt: skip
    return spec


def load_tune_spec(path: str | Path) -> TuneSpec:
    """Read and check a tuning spec (its ``config`` is relative to the spec's folder)."""
    path = Path(path)
    data, base = read_spec_file(path)
    try:
        return parse_tune_spec(data, base, path)
    except SpecError as exc:
        raise SpecError(f"{path}: {exc}") from None
