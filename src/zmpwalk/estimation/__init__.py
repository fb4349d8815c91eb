"""State estimation: the Luenberger observer fusing encoder CoM and FSR ZMP (eqs. 11-12), its
bias-augmented variant (eqs. 37-39) and the Kalman filter hiding the FSR delay (section VI).

Public names are imported lazily from their modules.
"""

from __future__ import annotations

from zmpwalk.lazy import lazy_exports

_EXPORTS = {
    "LuenbergerObserver": "zmpwalk.estimation.observer",
    "BiasObserver": "zmpwalk.estimation.observer",
    "DelayKalmanFilter": "zmpwalk.estimation.delay_filter",
    "EstimatorChain": "zmpwalk.estimation.observer",
    "EstimationConfig": "zmpwalk.estimation.config",
}

__all__, __getattr__ = lazy_exports(__name__, _EXPORTS)
