"""Analytical kinematics of the NAO legs and the whole-body centre of mass (the public facade).

Paper section VI uses the analytical leg inverse kinematics of Kofinas, Orfanoudakis and
Lagoudakis (2014); the observer of section III measures the CoM from the joint encoders
(``c_ENC`` of eq. 11). Both are derived from the chain geometry of ``nao_parameters.json``
(through :mod:`zmpwalk.nao.description`) and live in three modules by concern:

- :mod:`zmpwalk.nao.rotations`: the small 3x3 rotation algebra on plain float tuples;
- :mod:`zmpwalk.nao.leg_kinematics`: input validation, leg FK, closed-form leg IK, the IK with
  an imposed hip yaw-pitch and :func:`solve_legs` (frames, chain and branches documented there);
- :mod:`zmpwalk.nao.body_model`: :class:`BodyModel` (the 27-link tree with masses),
  :func:`joint_vector`, :func:`com_position` and :func:`com_in_foot_frame`.

This module re-exports their public names; import them from here.
"""

from __future__ import annotations

from zmpwalk.nao import body_model, leg_kinematics
from zmpwalk.nao.body_model import *  # noqa: F403 - the facade re-exports them
from zmpwalk.nao.leg_kinematics import *  # noqa: F403

__all__ = [*leg_kinematics.__all__, *body_model.__all__]
