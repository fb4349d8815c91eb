"""zmpwalk.lola: the real NAO v6 through LoLA.

- :mod:`zmpwalk.lola.protocol`: the wire format (896-byte sensor frames, actuator frames, the
  msgpack subset LoLA parses, LoLA's 25-joint order).
- :mod:`zmpwalk.lola.frames`: LoLA's raw frame -> the engine's ``SensorFrame`` (units, signs,
  kinematics), backend-free.
- :mod:`zmpwalk.lola.safety`: joint and rate limits, blends, sitting posture, fall and start checks.
- :mod:`zmpwalk.lola.robot`: :class:`~zmpwalk.lola.robot.LolaRobot`, the ``Robot`` backend.

Its section ``[lola]`` and its 12 ms period are :mod:`zmpwalk.config.lola`. Nothing here imports
``mujoco``: the simulator served the same way (``zmpwalk lola-sim``) is
:mod:`zmpwalk.sim.lola_server`. Deployment: docs/guide/real-nao.md.
"""
