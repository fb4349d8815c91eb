"""Test-suite set-up: Hypothesis profiles.

``ci`` (chosen when the ``CI`` environment variable is set, as ``.ci/run`` runs): derandomised
and without the example database, so a CI run draws the same examples every time. ``dev`` (the
default elsewhere): Hypothesis's random seed, the database under ``.hypothesis/``. To try the
property tests under many random seeds by hand::

    for s in $(seq 1 50); do .venv/bin/python -m pytest -q -p no:cacheprovider \\
        --hypothesis-seed=$s tests/test_gait_footsteps.py || echo "seed $s failed"; done
"""

from __future__ import annotations

import os

from hypothesis import settings

settings.register_profile("ci", derandomize=True, database=None, print_blob=True)
settings.register_profile("dev", print_blob=True)
settings.load_profile(
    os.environ.get("ZMPWALK_HYPOTHESIS_PROFILE", "ci" if os.environ.get("CI") else "dev")
)
