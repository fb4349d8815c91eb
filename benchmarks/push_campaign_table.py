"""Markdown tables of a push campaign's ``summary.json`` (quoted in docs/guide/campaigns.md).

Run the campaign first (benchmarks/push_campaign.toml; about 1872 runs), then::

    .venv/bin/python benchmarks/push_campaign_table.py runs/push_campaign/summary.json

prints survival per controller and phase, and the survival threshold (largest impulse at and
below which every run stood) per controller, phase and direction.
"""

from __future__ import annotations

import argparse
import json
import sys


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("summary", help="DIR/summary.json of a sweep with pushes")
    args = ap.parse_args(argv)
    s = json.load(open(args.summary))
    print(f"{s['rows']} of {s['runs']} runs ({s['failed']} failed), survival "
          f"{100 * s['survival_rate']:.1f} %\n")  # fmt: skip
    print("| controller | runs | fell | survival | ZMP RMSE x / y median [mm] "
          "| mean speed median [m/s] |")
    print("|---|---:|---:|---:|---:|---:|")
    for ctrl, g in s["by_controller"].items():
        rmse = f"{1e3 * g['zmp_rmse_m_x']['median']:.1f} / {1e3 * g['zmp_rmse_m_y']['median']:.1f}"
        print(f"| {ctrl} | {g['runs']} | {g['fell']} | {100 * g['survival_rate']:.1f} % | "
              f"{rmse} | {g['mean_speed_mps']['median']:.3f} |")  # fmt: skip
    by_phase = s["by_axis"].get("push.phase", {})
    if by_phase:
        print("\n| phase | " + " | ".join(s["by_controller"]) + " |")
        print("|---|" + "---:|" * len(s["by_controller"]))
        for phase, g in by_phase.items():
            rates = [g["controllers"].get(c, {}).get("survival_rate") for c in s["by_controller"]]
            print(f"| {phase} | " + " | ".join("n/a" if r is None else f"{100 * r:.1f} %"
                                               for r in rates) + " |")  # fmt: skip
    thresholds = s.get("push_threshold", {}).get("values", {})
    size = s.get("push_threshold", {}).get("size", "")
    unit = "N s" if size == "impulse_ns" else "N"
    for ctrl, phases in thresholds.items():
        directions = sorted({d for by in phases.values() for d in by}, key=float)
        print(f"\n{ctrl}: largest push {size} [{unit}] every run survived (at it and below)\n")
        print("| phase | " + " | ".join(f"{d}°" for d in directions) + " |")
        print("|---|" + "---:|" * len(directions))
        for phase, by in phases.items():
            cells = ["<min" if by.get(d) is None else f"{by[d]:g}" for d in directions]
            print(f"| {phase} | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
