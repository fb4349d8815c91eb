"""Campaigns of many walks: ``zmpwalk sweep`` (docs/guide/campaigns.md).

- :mod:`~zmpwalk.campaign.spec`: the spec file (axes over config keys, pushes, sampling) and
  its runs, each with a stable run key;
- :mod:`~zmpwalk.campaign.pushes`: a push placed by gait phase or time;
- :mod:`~zmpwalk.campaign.task`: one run on a worker, its metrics as a table row;
- :mod:`~zmpwalk.campaign.store`: the results table (Parquet dataset folder);
- :mod:`~zmpwalk.campaign.runner`: execution on Dask, resumable;
- :mod:`~zmpwalk.campaign.report`: ``summary.json`` and the plots.
"""

from zmpwalk.campaign.runner import SweepOutcome, run_sweep
from zmpwalk.campaign.spec import RunSpec, SpecError, SweepSpec, load_spec, parse_spec, run_key
from zmpwalk.campaign.store import ResultStore, read_results

__all__ = ["SpecError", "RunSpec", "SweepSpec", "load_spec", "parse_spec", "run_key",
           "SweepOutcome", "run_sweep", "ResultStore", "read_results"]  # fmt: skip
