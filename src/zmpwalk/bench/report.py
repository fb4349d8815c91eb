"""The stdout table of a results document and its JSON file."""

from __future__ import annotations

import json
import math
from pathlib import Path

__all__ = ["format_table", "format_markdown", "format_targets", "write_json"]


def _num(v) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    if v >= 100:
        return f"{v:,.0f}"
    return f"{v:.3g}" if v >= 10 else f"{v:.2f}"


def _pct(v) -> str:
    return "-" if v is None else f"{100 * v:.3g} %"


def format_table(report: dict, notes: bool = True) -> str:
    """The results as a fixed-width table: times [us] and their fraction of the 10 ms period."""
    period = report.get("control_period_us", 10_000.0)
    w = max([len(r["name"]) for r in report["results"]] + [20])
    head = (f"{'name':<{w}} {'median us':>10} {'p99 us':>10} {'max us':>10} {'calls':>7} "
            f"{'med/10ms':>9} {'p99/10ms':>9}")  # fmt: skip
    lines = [head, "-" * len(head)]
    for r in report["results"]:
        if "value" in r:
            lines.append(f"{r['name']:<{w}} {'value ' + format(r['value'], '.3g') + 'x':>32} "
                         f"{r['calls']:>7}")  # fmt: skip
            continue
        lines.append(
            f"{r['name']:<{w}} {_num(r['median_us']):>10} {_num(r['p99_us']):>10} "
            f"{_num(r['max_us']):>10} {r['calls']:>7} {_pct(r['median_us'] / period):>9} "
            f"{_pct(r['p99_us'] / period):>9}"
        )
    out = "\n".join(lines)
    if notes:
        out += "\n\nnotes:\n" + "\n".join(
            f"  {r['name']}: {r['notes']}" for r in report["results"] if r.get("notes")
        )
    return out


def format_markdown(report: dict) -> str:
    """The results as a Markdown table (for ``docs/guide/benchmarks.md``), then the targets."""
    period = report.get("control_period_us", 10_000.0)
    lines = [
        "| name | median [us] | p99 [us] | max [us] | calls | median / 10 ms | p99 / 10 ms |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for r in report["results"]:
        if "value" in r:
            value = f"**{r['value']:.3g}x** (ratio)"
            lines.append(f"| `{r['name']}` | {value} | | | {r['calls']} | | |")
            continue
        lines.append(
            f"| `{r['name']}` | {_num(r['median_us'])} | {_num(r['p99_us'])} | "
            f"{_num(r['max_us'])} | {r['calls']} | {_pct(r['median_us'] / period)} | "
            f"{_pct(r['p99_us'] / period)} |"
        )
    marks = {True: "met", False: "**missed**", None: "not measured"}
    lines += ["", "| target | measured | |", "|---|---|---|"]
    lines += [f"| {t['target']} | {t['measured']} | {marks[t['met']]} |" for t in report["targets"]]
    return "\n".join(lines)


def format_targets(report: dict) -> str:
    marks = {True: "MET   ", False: "MISSED", None: "n/a   "}
    return "targets:\n" + "\n".join(
        f"  [{marks[t['met']]}] {t['target']}: {t['measured']}" for t in report["targets"]
    )


def write_json(report: dict, path: str | Path) -> Path:
    """Write ``report`` to ``path`` (NaN written as null); returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(_clean(report), indent=2, allow_nan=False) + "\n")
    return path


def _clean(obj):
    """JSON-safe copy: NaN/inf -> None, numpy scalars -> Python, tuples -> lists."""
    try:
        import numpy as np

        if isinstance(obj, np.generic):
            obj = obj.item()
    except ImportError:  # pragma: no cover
        pass
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    return obj
