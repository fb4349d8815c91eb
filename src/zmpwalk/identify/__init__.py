"""System identification of the robot's commanded-to-real CoM dynamics (``zmpwalk identify``).

Backend-free: the experiments run on any :class:`~zmpwalk.nao.interface.Robot`
(:mod:`~zmpwalk.identify.experiment`), the model is :mod:`~zmpwalk.identify.model`, the fits
(time domain, frequency domain, and a direct reading of the step response) are
:mod:`~zmpwalk.identify.fit`; :mod:`~zmpwalk.identify.report` writes ``plant.toml``,
``identify.json``, ``identify.csv`` and ``identify.png``.
"""

from zmpwalk.identify.config import IdentifyConfig

__all__ = ["IdentifyConfig"]
