"""zmpwalk.lola: the real NAO v6 through LoLA, and the simulated NAO served the same way.

- :mod:`zmpwalk.lola.protocol`: the wire format (896-byte sensor frames, actuator frames, the
  msgpack subset LoLA parses, LoLA's 25-joint order).
- :mod:`zmpwalk.lola.frames`: LoLA's raw frame -> the engine's ``SensorFrame`` (units, signs,
  kinematics), backend-free.
- :mod:`zmpwalk.lola.safety`: joint and rate limits, blends, sitting posture, fall and start checks.
- :mod:`zmpwalk.lola.robot`: :class:`~zmpwalk.lola.robot.LolaRobot`, the ``Robot`` backend.
- :mod:`zmpwalk.lola.server`: ``zmpwalk lola-sim`` (needs ``mujoco``).

Nothing here imports ``mujoco`` except the server. Deployment: docs/real-nao.md.
"""
