"""The NAO, backend-free: what the walk needs of the robot on any :class:`Robot`.

- :mod:`zmpwalk.nao.description`: the NAO H25 constants (joints, limits, links, masses, soles,
  FSRs) from ``data/nao_parameters.json``, and the joint-index maps; the one place for them.
- :mod:`zmpwalk.nao.interface`: :class:`Robot` (read sensors, command joints, step),
  :class:`SensorFrame`, :class:`GroundTruth` (simulators only).
- :mod:`zmpwalk.nao.kinematics`: analytical leg FK/IK and the whole-body CoM (eq. 11), the
  facade of :mod:`~zmpwalk.nao.leg_kinematics`, :mod:`~zmpwalk.nao.body_model` and
  :mod:`~zmpwalk.nao.rotations` (the small 3x3 algebra they share).
- :mod:`zmpwalk.nao.whole_body`: whole-body IK (torso placement on the commanded CoM, legs).
- :mod:`zmpwalk.nao.odometry`: legged odometry (encoder CoM and FSR ZMP in the walk's frame).
- :mod:`zmpwalk.nao.stabilizer`, :mod:`zmpwalk.nao.actuation`: the IMU ankle stabilizer and the
  actuation-error correction (section VI).
- :mod:`zmpwalk.nao.posture`: default and crouched postures.
- :mod:`zmpwalk.nao.disturbances`: pushes on the torso (what a backend that can push applies).

Nothing here imports a simulator: the backends (:mod:`zmpwalk.sim.mujoco`, a real robot) sit
beside this package.
"""
