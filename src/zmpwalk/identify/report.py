"""What ``zmpwalk identify`` leaves behind: ``plant.toml``, ``identify.json``, ``identify.csv``,
``identify.png``.

- ``plant.toml``: the ``[plant]`` table (the time-domain fit of eq. P1, the mode with its fast
  share; forward axis in the scalar keys, the lateral axis in the ``_y`` keys; one axis
  identified: both) and the ``[estimation]`` table with the FSR delay read off the recording
  (``fsr_delay_samples``, :mod:`zmpwalk.identify.fsr_delay`: the lateral axis where it was
  identified), loadable with ``--config``;
- ``identify.json``: per axis the three readings (time fit, frequency fit, direct step
  reading) and the time fits of the alternative models (the mode alone, the mode with a lead
  zero; not in ``[plant]``), with their
  fit quality, the mean lags, whether the axes differ materially, the experiment schedule and
  the configuration;
- ``identify.csv``: the log, one row per control tick and axis (command, measured CoM, true CoM
  where the backend has it, tilt, both models' responses);
- ``identify.png``: per axis the averaged step response, the chirp, the residual and the
  frequency response, measured against both fits.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from zmpwalk.identify.fit import AxisResult
from zmpwalk.identify.model import SecondOrderDelay
from zmpwalk.model.config import PlantConfig
from zmpwalk.settings import ConfigError, from_mapping

__all__ = [
    "plant_table",
    "estimation_table",
    "axes_comparison",
    "summary",
    "write_outputs",
    "FILES",
    "CSV_COLUMNS",
]

FILES = {"plant": "plant.toml", "json": "identify.json", "log": "identify.csv",
         "plot": "identify.png"}  # fmt: skip
CSV_COLUMNS = ("axis", "t", "segment", "u", "y", "y_cross", "truth", "tilt", "model_time",
               "model_frequency", "zmp")  # fmt: skip
# what "differ materially" means between the axes' fits (relative, except the delay)
MATERIAL = {"mode_hz": 0.10, "damping": 0.20, "dc_gain": 0.10}
MATERIAL_DELAY_S = 0.01


def plant_table(results: list[AxisResult]) -> dict[str, float]:
    """The ``[plant]`` keys from the time-domain fits: x in the scalar keys (y if x was not
    identified), y in the ``_y`` keys (x's again if y was not identified: the section's lateral
    defaults are another robot's). Raises ``ValueError`` if a value is outside the section's
    allowed range (the fit then describes no robot the balance layer can use)."""
    by_axis = {r.recording.axis: r.time.plant.as_dict() for r in results}
    table = dict(by_axis.get("x", by_axis.get("y", {})))
    table.update({f"{k}_y": v for k, v in by_axis.get("y", table).items()})
    table = {k: round(v, 4) for k, v in table.items()}
    try:
        from_mapping(PlantConfig, table, prefix="plant.")
    except ConfigError as exc:
        raise ValueError(f"the identified model does not fit the [plant] section: {exc}") from None
    return table


def estimation_table(
    results: list[AxisResult], design_ts: float | None = None
) -> tuple[dict[str, int], str | None]:
    """The ``[estimation]`` keys read off the recordings, ``({"fsr_delay_samples": n}, axis)``:
    the lateral axis's FSR delay where it was identified (the sagittal reading is biased by the
    cart-table's model error, :mod:`zmpwalk.identify.fsr_delay`), else the forward one's, in
    samples of ``design_ts`` (the configuration's ``model.ts``, which a walk retimes to its
    robot's period) or of the recording's period; ``({}, None)`` without FSR data."""
    by_axis = {r.recording.axis: r.fsr_delay for r in results if r.fsr_delay is not None}
    for axis in ("y", "x"):
        if axis in by_axis:
            d = by_axis[axis]
            n = d.ticks if design_ts is None else int(round(d.seconds / design_ts))
            return {"fsr_delay_samples": n}, axis
    return {}, None


def axes_comparison(results: list[AxisResult]) -> dict[str, Any]:
    """Whether the x and y fits differ materially (thresholds :data:`MATERIAL`)."""
    by_axis = {r.recording.axis: r.time.plant.as_dict() for r in results}
    if set(by_axis) != {"x", "y"}:
        return {"compared": False}
    x, y = by_axis["x"], by_axis["y"]
    rel = {k: (y[k] - x[k]) / x[k] for k in MATERIAL}
    differ = [k for k, lim in MATERIAL.items() if abs(rel[k]) > lim]
    if abs(y["delay_s"] - x["delay_s"]) > MATERIAL_DELAY_S:
        differ.append("delay_s")
    return {
        "compared": True,
        "relative_difference_y_vs_x": rel,
        "delay_difference_s": y["delay_s"] - x["delay_s"],
        "thresholds": {**MATERIAL, "delay_s (absolute)": MATERIAL_DELAY_S},
        "differ_materially": bool(differ),
        "differing_keys": differ,
    }


def _plant_json(p: SecondOrderDelay) -> dict[str, float]:
    out = {**p.as_dict(), "lag_s": p.lag_s}
    if p.lead_s:
        out["lead_s"] = p.lead_s
    if not p.fast_share:
        del out["fast_share"], out["fast_lag_s"]
    return out


def _fit_json(tf) -> dict[str, Any]:
    return {
        **_plant_json(tf.plant), "offset_m": tf.offset, "fit_percent": tf.fit_percent,
        "residual_rms_m": tf.residual_rms, "segment_fit_percent": tf.segment_fit_percent,
    }  # fmt: skip


def _axis_json(r: AxisResult) -> dict[str, Any]:
    s, tf, ff = r.step, r.time, r.frequency
    rec = r.recording
    out: dict[str, Any] = {
        "time_domain_fit": _fit_json(tf),
        "time_domain_fit_plain": _fit_json(r.time_plain),
        "time_domain_fit_with_lead": _fit_json(r.time_with_lead),
        "step_response_reading": {
            "dc_gain": s.dc_gain, "overshoot": s.overshoot, "peak_time_s": s.peak_time_s,
            "rise_time_10_90_s": s.rise_time_s, "damped_hz": s.damped_hz, "damping": s.damping,
            "mode_hz": s.mode_hz, "delay_s": s.delay_s, "lag_s": s.lag_s,
        },
        "max_tilt_rad": float(np.max(rec.tilt)),
        "max_cross_axis_motion_m": float(np.ptp(rec.y_cross)),
    }  # fmt: skip
    if rec.truth is not None:
        out["encoder_minus_truth_rms_m"] = float(
            np.sqrt(np.mean((rec.y - rec.truth - np.mean(rec.y - rec.truth)) ** 2))
        )
    d = r.fsr_delay
    if d is not None:
        out["fsr_delay"] = {
            "ticks": d.ticks, "seconds": d.seconds,
            "residual_rms_m": float(d.residual_rms[d.ticks]), "contrast": d.contrast,
            "residual_rms_by_lag_m": [float(v) for v in d.residual_rms],
        }  # fmt: skip
    if ff is not None:
        out["frequency_domain_fit"] = {
            **_plant_json(ff.plant), "chirp_fit_percent": ff.fit_percent,
            "rms_log_error": ff.rms_log_error, "band_hz": [float(ff.f_hz[0]), float(ff.f_hz[-1])],
        }  # fmt: skip
    return out


def summary(
    results: list[AxisResult], context: dict[str, Any], design_ts: float | None = None
) -> dict[str, Any]:
    """The ``identify.json`` document (``design_ts``: :func:`estimation_table`)."""
    estimation, axis = estimation_table(results, design_ts)
    return {
        "plant": plant_table(results),
        "estimation": estimation,
        "estimation_axis": axis,
        "lag_note": "lag_s = delay_s + fast_share fast_lag_s + (1 - fast_share) (2 damping / "
        "(2 pi mode_hz) - lead_s), the centroid of the impulse response; the step reading's "
        "lag_s is the area between the normalised step response and 1 (model-free)",
        "axes": {r.recording.axis: _axis_json(r) for r in results},
        "axes_comparison": axes_comparison(results),
        "schedule": [
            {"name": s.name, "kind": s.kind, "start_s": s.start * results[0].recording.dt,
             "duration_s": (s.stop - s.start) * results[0].recording.dt, "size_m": s.size}
            for s in results[0].recording.segments
        ],  # fmt: skip
        **context,
    }


def _toml_value(v: float) -> str:
    return repr(float(v))


def _write_toml(
    path: Path, table: dict[str, float], header: list[str], estimation: dict[str, int]
) -> None:
    lines = [f"# {h}" for h in header] + ["[plant]"]
    lines += [f"{k} = {_toml_value(v)}" for k, v in table.items()]
    if estimation:
        lines += ["", "[estimation]"] + [f"{k} = {int(v)}" for k, v in estimation.items()]
    path.write_text("\n".join(lines) + "\n")


def _write_csv(path: Path, results: list[AxisResult]) -> None:
    with path.open("w") as fh:
        fh.write(",".join(CSV_COLUMNS) + "\n")
        for r in results:
            rec = r.recording
            seg = np.full(len(rec.t), "", dtype=object)
            for s in rec.segments:
                seg[s.start:s.stop] = s.name
            truth = rec.truth if rec.truth is not None else np.full(len(rec.t), math.nan)
            zmp = rec.zmp if rec.zmp is not None else np.full(len(rec.t), math.nan)
            freq = (r.frequency.plant.simulate(rec.u, rec.dt) + r.time.offset
                    if r.frequency is not None else np.full(len(rec.t), math.nan))  # fmt: skip
            for k in range(len(rec.t)):
                vals = (rec.t[k], seg[k], rec.u[k], rec.y[k], rec.y_cross[k], truth[k],
                        rec.tilt[k], r.time.model[k], freq[k], zmp[k])  # fmt: skip
                fh.write(rec.axis + "," + ",".join(
                    v if isinstance(v, str) else f"{v:.7g}" for v in vals) + "\n")  # fmt: skip


def write_outputs(
    out: Path, results: list[AxisResult], context: dict[str, Any], header: list[str],
    design_ts: float | None = None,
) -> dict[str, Any]:
    """Write the four files into ``out``; returns the ``identify.json`` document."""
    from zmpwalk.identify.plots import plot_identification

    out.mkdir(parents=True, exist_ok=True)
    doc = summary(results, context, design_ts)
    doc["files"] = dict(FILES)
    _write_toml(out / FILES["plant"], doc["plant"], header, doc["estimation"])
    (out / FILES["json"]).write_text(json.dumps(_finite(doc), indent=2, allow_nan=False) + "\n")
    _write_csv(out / FILES["log"], results)
    plot_identification(out / FILES["plot"], results)
    return doc


def _finite(obj: Any) -> Any:
    """JSON-safe: NaN and infinities become null."""
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, np.integer):
        return int(obj)
    return obj
