"""Campaign specs: a TOML file naming a base configuration, axes over config keys and pushes.

The format (docs/guide/campaigns.md)::

    config = "base.toml"            # optional, relative to the spec
    [axes]                          # any config key "section.key"
    "engine.controller" = ["preview", "lmpc-constrained"]
    "sensors.seed" = { start = 0, stop = 2, step = 1 }
    [pushes]                        # one push per run (zmpwalk.campaign.pushes)
    impulse_ns = [1.0, 2.0]
    direction_deg = [0, 90, 180, 270]
    phase = ["single_start", "single_mid", "double"]
    [sampling]                      # optional: the full grid (default) or random samples
    mode = "random"
    samples = 200
    seed = 0

:func:`load_spec` checks everything before any run: unknown keys, bad values (each axis value
against the configuration's own ranges), and then every run's configuration and push. Each run
is a :class:`RunSpec` whose ``key`` is a hash of its resolved configuration and push.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from zmpwalk.campaign.pushes import check_push_keys, check_push_value, resolve_push
from zmpwalk.campaign.values import AxisValues, SpecError, parse_axis
from zmpwalk.config import Config, ConfigError, config_from_mapping, config_to_mapping, load_config

__all__ = ["SpecError", "RunSpec", "SweepSpec", "load_spec", "parse_spec", "read_spec_file", "run_key"]

TOP_KEYS = ("config", "axes", "pushes", "sampling")
SAMPLING_KEYS = ("mode", "samples", "seed")
MAX_RUNS = 1_000_000


def run_key(config: dict, push: dict | None) -> str:
    """Stable key of a run: SHA-256 (first 16 hex digits) of its resolved config and push."""
    text = json.dumps({"config": config, "push": push}, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@dataclass
class RunSpec:
    """One run: its axis values (as given), the resolved configuration and push, its key."""

    axes: dict[str, Any]
    config: dict[str, Any]
    push: dict | None
    key: str = ""

    def __post_init__(self) -> None:
        if not self.key:
            self.key = run_key(self.config, self.push)

    def task(self) -> dict:
        """Plain data for a worker (:func:`zmpwalk.campaign.task.run_task`)."""
        return {"key": self.key, "axes": self.axes, "config": self.config, "push": self.push}


@dataclass
class SweepSpec:
    """A parsed spec: where it came from, its axes and how they combine."""

    path: Path | None
    base: dict[str, Any]
    axes: dict[str, AxisValues]
    pushes: dict[str, AxisValues]
    mode: str = "grid"
    samples: int | None = None
    seed: int = 0
    runs: list[RunSpec] = field(default_factory=list)

    @property
    def axis_names(self) -> list[str]:
        """Column names of the axes: config keys as given, push keys as ``push.<key>``."""
        return [*self.axes, *(f"push.{k}" for k in self.pushes)]


def _config_axis(name: str, raw: Any, base: dict) -> AxisValues:
    section, _, key = name.partition(".")
    if not key or "." in key:
        raise SpecError(f"axes: {name!r} is not a config key (write \"section.key\")")
    if section not in base:
        raise SpecError(
            f"axes: unknown config section {section!r} in {name!r} "
            f"(sections: {', '.join(base)})"
        )
    if key not in base[section]:
        raise SpecError(
            f"axes: unknown config key {name} (known keys of {section}: "
            f"{', '.join(sorted(base[section]))})"
        )
    tuple_key = isinstance(base[section][key], list)
    if tuple_key and isinstance(raw, list) and not all(isinstance(v, list) for v in raw):
        raw = [raw]  # a flat list for a tuple-valued key is one value
    axis = parse_axis(f"axes.{name}", raw)
    for i, value in enumerate(axis.values):
        _set_checked(base, name, value, f"axes.{name}" + (f"[{i}]" if len(axis.values) > 1 else ""))
    for bound in (axis.low, axis.high):
        if bound is not None:
            _set_checked(base, name, bound, f"axes.{name}")
    return axis


def _set_checked(base: dict, name: str, value: Any, where: str) -> None:
    section, key = name.split(".")
    data = {s: dict(v) for s, v in base.items()}
    data[section][key] = value
    try:
        config_from_mapping(data)
    except ConfigError as exc:
        raise SpecError(f"{where} = {value!r}: {exc}") from None


def _sampling(raw: Any) -> tuple[str, int | None, int]:
    if not isinstance(raw, dict):
        raise SpecError(f"sampling: expected a table, got {raw!r}")
    unknown = sorted(set(raw) - set(SAMPLING_KEYS))
    if unknown:
        known = ", ".join(SAMPLING_KEYS)
        raise SpecError(f"unknown key sampling.{unknown[0]} (known keys of sampling: {known})")
    mode = raw.get("mode", "grid")
    if mode not in ("grid", "random"):
        raise SpecError(f"sampling.mode = {mode!r} is not allowed (one of 'grid', 'random')")
    samples, seed = raw.get("samples"), raw.get("seed", 0)
    if mode == "random":
        if isinstance(samples, bool) or not isinstance(samples, int) or not 0 < samples <= MAX_RUNS:
            raise SpecError(f"sampling.samples: random sampling needs an integer from 1 to "
                            f"{MAX_RUNS}, got {samples!r}")  # fmt: skip
    elif samples is not None:
        raise SpecError("sampling.samples: only for mode = \"random\" (the grid runs every point)")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise SpecError(f"sampling.seed must be an integer >= 0, got {seed!r}")
    return mode, samples, seed


def _combinations(spec: SweepSpec):
    """Axis value dicts, one per run, in a fixed order (grid order, or the random draws)."""
    axes = {**spec.axes, **{f"push.{k}": v for k, v in spec.pushes.items()}}
    names = list(axes)
    if spec.mode == "grid":
        continuous = [n for n, a in axes.items() if a.continuous]
        if continuous:
            raise SpecError(f"{continuous[0]}: low/high can only be sampled (sampling.mode = "
                            "\"random\"); give a list or start/stop/step for a grid")  # fmt: skip
        total = int(np.prod([len(a.values) for a in axes.values()], dtype=float))
        if total > MAX_RUNS:
            raise SpecError(f"the grid has {total} runs (at most {MAX_RUNS}); sample it instead")
        for combo in itertools.product(*(axes[n].values for n in names)):
            yield dict(zip(names, combo, strict=True))
        return
    rng = np.random.default_rng(spec.seed)
    for _ in range(spec.samples):
        yield {n: axes[n].draw(rng) for n in names}


def _resolve(spec: SweepSpec, values: dict, configs: dict) -> RunSpec:
    """The run of one combination; ``configs`` caches the configurations built so far (runs
    that differ only in their push share one: building a Config costs milliseconds)."""
    where = ", ".join(f"{k} = {v!r}" for k, v in values.items())
    config_values = json.dumps([values[name] for name in spec.axes])
    if config_values not in configs:
        data = {s: dict(v) for s, v in spec.base.items()}
        for name in spec.axes:
            section, key = name.split(".")
            data[section][key] = values[name]
        try:
            cfg = config_from_mapping(data)
        except ConfigError as exc:
            raise SpecError(f"run with {where}: {exc}") from None
        configs[config_values] = (cfg, config_to_mapping(cfg))
    cfg, mapping = configs[config_values]
    push = None
    if spec.pushes:
        push_values = {k: values[f"push.{k}"] for k in spec.pushes}
        try:
            push = resolve_push(cfg, push_values)
        except SpecError as exc:
            raise SpecError(f"run with {where}: {exc}") from None
    return RunSpec(axes=dict(values), config=mapping, push=push)


def parse_spec(data: dict, base: Config | None = None, path: Path | None = None) -> SweepSpec:
    """A spec from its parsed TOML ``data`` on the ``base`` configuration (default: defaults).

    Every run is resolved (configuration built and validated, push placed) here, so a bad spec
    fails before anything runs. Raises :class:`SpecError` naming the key and the value.
    """
    unknown = sorted(set(data) - set(TOP_KEYS))
    if unknown:
        raise SpecError(f"unknown key {unknown[0]} (known keys of a spec: {', '.join(TOP_KEYS)})")
    base_map = config_to_mapping(Config() if base is None else base)
    raw_axes, raw_pushes = data.get("axes", {}), data.get("pushes", {})
    for name, raw in (("axes", raw_axes), ("pushes", raw_pushes)):
        if not isinstance(raw, dict):
            raise SpecError(f"{name}: expected a table, got {raw!r}")
    axes = {name: _config_axis(name, raw, base_map) for name, raw in raw_axes.items()}
    pushes: dict[str, AxisValues] = {}
    if raw_pushes:
        check_push_keys(raw_pushes)
        for key, raw in raw_pushes.items():
            axis = parse_axis(f"pushes.{key}", raw)
            for value in (*axis.values, *(b for b in (axis.low, axis.high) if b is not None)):
                check_push_value(key, value)
            pushes[key] = axis
    mode, samples, seed = _sampling(data.get("sampling", {}))
    spec = SweepSpec(path, base_map, axes, pushes, mode, samples, seed)
    seen: set[str] = set()
    configs: dict[str, tuple[Config, dict]] = {}
    for values in _combinations(spec):
        run = _resolve(spec, values, configs)
        if run.key not in seen:  # random draws may repeat a point; grid axes may repeat values
            seen.add(run.key)
            spec.runs.append(run)
    return spec


def read_spec_file(path: str | Path):
    """A spec file's TOML table and the configuration its ``config`` names (relative to the
    spec's folder; None without one); a :class:`SpecError` naming the file otherwise."""
    path = Path(path)
    try:
        with path.open("rb") as fh:
            data = tomllib.load(fh)
    except FileNotFoundError:
        raise SpecError(f"spec file not found: {path}") from None
    except IsADirectoryError:
        raise SpecError(f"{path}: is a folder, not a TOML file") from None
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"{path}: not valid TOML ({exc})") from None
    base = None
    if "config" in data:
        if not isinstance(data["config"], str):
            raise SpecError(f"{path}: config must be a file name, got {data['config']!r}")
        config_path = path.parent / data["config"]
        try:
            base = load_config(config_path)
        except ConfigError as exc:
            text = str(exc)
            text = text if str(config_path) in text else f"{config_path}: {text}"
            raise SpecError(text) from None
    return data, base


def load_spec(path: str | Path) -> SweepSpec:
    """Read and check a spec file (its ``config`` is relative to the spec's folder)."""
    path = Path(path)
    data, base = read_spec_file(path)
    try:
        return parse_spec(data, base, path)
    except SpecError as exc:
        raise SpecError(f"{path}: {exc}") from None
