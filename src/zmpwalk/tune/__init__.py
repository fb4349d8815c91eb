"""Tuning on the campaign engine: ``zmpwalk tune`` (docs/tuning.md).

- :mod:`~zmpwalk.tune.spec`: the spec (searched keys and ranges, objectives, constraints, the
  search and proof batches of walks), checked before any trial;
- :mod:`~zmpwalk.tune.objectives`: a statistic of a metric over a batch of walks;
- :mod:`~zmpwalk.tune.study`: the Optuna study, its trials run as Dask tasks, resumable;
- :mod:`~zmpwalk.tune.report`: ``trials.parquet``, ``best.toml``, the plots, the held-out
  proof and ``summary.json``.
"""

from zmpwalk.tune.spec import TuneSpec, load_tune_spec, parse_tune_spec
from zmpwalk.tune.study import TuneOutcome, run_tune

__all__ = ["TuneSpec", "load_tune_spec", "parse_tune_spec", "TuneOutcome", "run_tune"]
