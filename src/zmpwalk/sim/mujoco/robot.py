"""The MuJoCo backend of :class:`~zmpwalk.nao.interface.Robot`: a simulated NAO H25 V5.

Physics runs at ``RobotConfig.physics_dt`` (1 kHz, ``implicitfast``); each :meth:`MujocoNao.step`
advances one control period (10 ms = 10 physics steps) with the servo targets held constant
(zero-order hold, as NAO's 100 Hz joint commands), then reads the sensors once.

Servos (:mod:`zmpwalk.sim.mujoco.mjcf`): MuJoCo position actuators, torque
``s kp (q* - q) - kv q_dot`` clipped to the joint's torque limit (``s``: the joint's stiffness
0-1, :meth:`MujocoNao.set_stiffness`, 1 after a reset). Commanded targets are clipped to the
joint range and their
rate to the joint's ``velocity_limit`` (json: the motors' no-load speed): a target moves at most
``velocity_limit * control_dt`` per tick. With ``RobotConfig.command_delay_ticks = N`` the
targets in force at the start of :meth:`MujocoNao.step` pass through a FIFO of N ticks: the target
commanded before step ``k`` drives the servos during step ``k + N`` (``applied_targets``).
``RHipYawPitch`` has no servo of its own: it is slaved
to ``LHipYawPitch`` (one motor on NAO, as NAOqi, a target for it is replaced by the left one).

FSRs: the ground contact forces on each foot box are reduced to the foot's normal load and CoP,
then distributed onto its 4 FSRs (:func:`zmpwalk.sim.mujoco.sensors.distribute_to_fsrs`, rigid
sole on 4 compression-only springs), so the FSRs' CoP equals the contact CoP whenever it lies within
their hull. The IMU uses MuJoCo's accelerometer, gyro and frame-orientation sensors at the json's
torso IMU position. :class:`~zmpwalk.sim.mujoco.sensors.SensorModel` then applies the profile.
"""

from __future__ import annotations

import collections
import math
import os
import sys
import time
from collections.abc import Iterable, Mapping

import numpy as np

from zmpwalk.config.sim import RobotConfig, SensorConfig
from zmpwalk.nao import description as nao
from zmpwalk.nao.description import JOINT_INDEX
from zmpwalk.nao.disturbances import Push
from zmpwalk.nao.interface import GroundTruth, JointTargets, Robot, SensorFrame, stiffness_array
from zmpwalk.nao.posture import crouch_posture
from zmpwalk.sim.health import PhysicsHealth
from zmpwalk.sim.mujoco import mjcf, require_mujoco
from zmpwalk.sim.mujoco.sensors import (
    FSR_XY_IN_FOOT,
    FsrLayout,
    RawReadings,
    SensorModel,
    cop_from_wrench,
)

mujoco = require_mujoco()

__all__ = ["MujocoNao"]

SIDES = ("left", "right")
_SENSOR_BIT = int(mujoco.mjtDisableBit.mjDSBL_SENSOR)
# MuJoCo's warnings of a diverging simulation (it resets the state after them)
UNSTABLE_WARNINGS = {
    name: int(getattr(mujoco.mjtWarning, name))
    for name in ("mjWARN_BADQPOS", "mjWARN_BADQVEL", "mjWARN_BADQACC")
}


def _mujoco_warning(message: str) -> None:
    """MuJoCo's warning handler: one line on stderr instead of MuJoCo's own MUJOCO_LOG.TXT in
    the working directory (the physics health check reports instabilities itself)."""
    try:
        print(f"warning: MuJoCo: {message.strip()}", file=sys.stderr)
    except (OSError, ValueError):
        pass


mujoco.set_mju_user_warning(_mujoco_warning)


def has_display() -> bool:
    """Whether a display exists for the interactive viewer (X11 or Wayland)."""
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


class MujocoNao(Robot):
    """Simulated NAO behind the :class:`Robot` interface (plus simulation-only ground truth).

    Args:
        robot_cfg: physics, servos, ground, fall test (:class:`RobotConfig`).
        sensor_cfg: sensor profile (:class:`SensorConfig`); ``read()`` applies it.
        posture: initial joint angles (26,) in ``JOINT_NAMES`` order, also the initial servo
            targets; default: the crouch with the CoM 0.26 m high (:func:`crouch_posture`).
            The robot starts upright, both soles on z = 0, the feet's midpoint at the origin.
        disturbances: pushes (:class:`~zmpwalk.nao.disturbances.Push`) on the torso.
        viewer: open ``mujoco.viewer`` (passive) if a display is available.
    """

    has_truth = True
    has_stiffness = stiffness_is_gain = True

    def __init__(
        self,
        robot_cfg: RobotConfig | None = None,
        sensor_cfg: SensorConfig | None = None,
        posture: np.ndarray | None = None,
        disturbances: Iterable[Push] = (),
        viewer: bool = False,
    ):
        self.cfg = RobotConfig() if robot_cfg is None else robot_cfg
        self.sensor_cfg = SensorConfig() if sensor_cfg is None else sensor_cfg
        if not isinstance(self.cfg, RobotConfig):
            raise ValueError(f"robot_cfg must be a RobotConfig, got {type(self.cfg).__name__}")
        if not isinstance(self.sensor_cfg, SensorConfig):
            raise ValueError(
                f"sensor_cfg must be a SensorConfig, got {type(self.sensor_cfg).__name__}"
            )
        self.model = mjcf.load_model(self.cfg)
        self.data = mujoco.MjData(self.model)
        self._kin = mujoco.MjData(self.model)  # forward kinematics from the encoders
        m = self.model
        self._qadr = np.array([m.jnt_qposadr[m.joint(n).id] for n in nao.JOINT_NAMES])
        first = int(self._qadr[0])
        contiguous = np.array_equal(self._qadr, np.arange(first, first + len(self._qadr)))
        # the encoders' qpos entries: a slice (a view, no gather) when contiguous
        self._qsel = slice(first, first + len(self._qadr)) if contiguous else self._qadr
        self._torso = m.body("torso").id
        self._act_index = np.array(
            [JOINT_INDEX[m.actuator(i).name] for i in range(m.nu)], dtype=int
        )
        self._kp = m.actuator_gainprm[:, 0].copy()  # the servos' gains at stiffness 1
        self._stiffness = np.ones(len(nao.JOINT_NAMES))
        self._left_hyp = JOINT_INDEX["LHipYawPitch"]
        self._right_hyp = JOINT_INDEX["RHipYawPitch"]
        self._sole_site = {s: m.site(mjcf.SOLE_SITES[s]).id for s in SIDES}
        self._sole_ids = np.array([self._sole_site[s] for s in SIDES])
        self._ankle_bodies = np.array([m.body(nao.ANKLE_LINK[s]).id for s in SIDES])
        ext = self.data.cfrc_ext  # row views (MjData's buffers live as long as the data)
        self._ankle_ext = tuple(ext[int(b)] for b in self._ankle_bodies)
        self._tree_com = self.data.subtree_com[self._torso]
        self._fsr_xy = [FSR_XY_IN_FOOT[s] for s in SIDES]
        self._zero2 = np.zeros(2)
        self._zero2.setflags(write=False)
        self._sens = {
            name: slice(m.sensor_adr[m.sensor(name).id],
                        m.sensor_adr[m.sensor(name).id] + m.sensor_dim[m.sensor(name).id])
            for name in ("imu_acc", "imu_gyro", "imu_quat")
        }
        self._sens_slices = tuple(self._sens[n] for n in ("imu_acc", "imu_gyro", "imu_quat"))
        self._lo = np.array([nao.JOINT_LIMITS[n][0] for n in nao.JOINT_NAMES])
        self._hi = np.array([nao.JOINT_LIMITS[n][1] for n in nao.JOINT_NAMES])
        self._max_step = np.array(
            [nao.VELOCITY_LIMITS[n] for n in nao.JOINT_NAMES]
        ) * self.cfg.control_dt
        self._neg_max_step = -self._max_step
        self._fsr_layouts = tuple(FsrLayout(FSR_XY_IN_FOOT[s]) for s in SIDES)
        self._fsr_lists = tuple((xy[:, 0].tolist(), xy[:, 1].tolist()) for xy in self._fsr_xy)
        self._ankle_list = self._ankle_bodies.tolist()
        self._sole_list = self._sole_ids.tolist()
        self._sensor_model = SensorModel(self.sensor_cfg)
        self._disturbances: list[Push] = []
        for d in disturbances:
            self.add_disturbance(d)
        self._renderer = None  # the offscreen camera of render_frame
        self._viewer = None
        self._health = PhysicsHealth()
        self.reset(posture)
        if viewer:
            self.open_viewer()

    # ----------------------------------------------------------------- setup
    def reset(self, posture: np.ndarray | None = None) -> None:
        """Put the robot upright in ``posture`` with both soles on the ground, at rest, t = 0."""
        q = crouch_posture(0.26) if posture is None else np.array(posture, dtype=float)
        if q.shape != (len(nao.JOINT_NAMES),):
            raise ValueError(f"posture must have shape ({len(nao.JOINT_NAMES)},), got {q.shape}")
        if not np.all(np.isfinite(q)):
            raise ValueError("posture must be finite")
        q = np.clip(q, self._lo, self._hi)
        q[self._right_hyp] = q[self._left_hyp]
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        d.qpos[self._qadr] = q
        d.qpos[0:3] = 0.0
        d.qpos[3:7] = (1.0, 0.0, 0.0, 0.0)
        mujoco.mj_kinematics(m, d)
        soles = np.array([d.site_xpos[self._sole_site[s]] for s in SIDES])
        d.qpos[0] = -soles[:, 0].mean()
        d.qpos[1] = -soles[:, 1].mean()
        d.qpos[2] = -soles[:, 2].min()
        self._target = q.copy()
        self._applied = q.copy()
        self._pending = collections.deque(q.copy() for _ in range(self.cfg.command_delay_ticks))
        d.ctrl[:] = q[self._act_index]
        self.set_stiffness(1.0)
        mujoco.mj_forward(m, d)
        self._tick = 0
        self._fallen = False
        self._fall_time: float | None = None
        self._sensor_model.reset()
        self._health.reset(d.xpos[self._torso], self._warning_counts())
        self._period_zmp: np.ndarray | None = None  # no control period has run yet
        self._capture()

    def add_disturbance(self, push: Push) -> None:
        """Add a push on the torso (times relative to t = 0)."""
        if not isinstance(push, Push):
            raise ValueError(f"disturbance must be a Push, got {type(push).__name__}")
        self._disturbances.append(push)

    # ------------------------------------------------------------ interface
    @property
    def control_dt(self) -> float:
        return self.cfg.control_dt

    @property
    def time(self) -> float:
        return self._tick * self.cfg.control_dt

    @property
    def fallen(self) -> bool:
        return self._fallen

    @property
    def fall_time(self) -> float | None:
        return self._fall_time

    @property
    def targets(self) -> np.ndarray:
        """The latest commanded targets (26,), after range and rate limiting (what the next
        step feeds the servos, or with ``command_delay_ticks`` the command pipeline)."""
        return self._target.copy()

    @property
    def applied_targets(self) -> np.ndarray:
        """The targets that drove the servos during the last step (26,) (simulation only):
        ``targets`` of ``command_delay_ticks`` steps earlier."""
        return (self._applied if self._pending else self._target).copy()

    def command(self, targets: JointTargets) -> None:
        if isinstance(targets, Mapping):
            new = self._target.copy()
            for name, value in targets.items():
                i = JOINT_INDEX.get(name)
                if i is None:
                    raise ValueError(
                        f"unknown joint {name!r} (allowed: {', '.join(nao.JOINT_NAMES)})"
                    )
                new[i] = value
        else:
            new = np.array(targets, dtype=float)
            if new.shape != self._target.shape:
                raise ValueError(
                    f"targets must be a mapping or have shape {self._target.shape}, got {new.shape}"
                )
        if not math.isfinite(new.sum()) and not np.isfinite(new).all():  # sum: the fast test
            bad = [nao.JOINT_NAMES[i] for i in np.flatnonzero(~np.isfinite(new))]
            raise ValueError(f"joint targets must be finite (bad: {', '.join(bad)})")
        new[self._right_hyp] = new[self._left_hyp]
        np.minimum(new, self._hi, out=new)  # clip to the range, then the rate
        np.maximum(new, self._lo, out=new)
        new -= self._target
        np.minimum(new, self._max_step, out=new)
        np.maximum(new, self._neg_max_step, out=new)
        self._target += new
        if not self._pending:
            self.data.ctrl[:] = self._target[self._act_index]

    @property
    def stiffness(self) -> np.ndarray:
        return self._stiffness.copy()

    def set_stiffness(self, stiffness) -> None:
        """Stiffness 0-1 per joint scales the servo's ``kp`` (not ``kv``: the motor's damping
        stays, as at stiffness 0 on the LoLA server); in force from the next :meth:`step`."""
        self._stiffness = stiffness_array(stiffness, self._stiffness)
        kp = self._kp * self._stiffness[self._act_index]
        self.model.actuator_gainprm[:, 0] = kp
        self.model.actuator_biasprm[:, 1] = -kp

    def step(self) -> None:
        """Advance one control period: ``substeps`` physics steps with the servo targets held.

        Work saved without changing the physics (bit for bit, ``tests/test_mujoco_nao.py``):
        the sensors are read once per control period, so MuJoCo's sensor stage is disabled
        during the substeps; and the first substep starts with ``mj_step2`` (acceleration,
        constraint forces, integration): its position and velocity stages were computed by
        the previous tick's ``mj_forward`` for this very state (only ``ctrl`` and the applied
        forces, acceleration-stage inputs, changed since). With a viewer open (which may edit
        the state) every substep is a full ``mj_step``.

        Raises :class:`~zmpwalk.sim.health.SimulationUnstable` when the physics diverged in this
        period (:class:`~zmpwalk.sim.health.PhysicsHealth`: MuJoCo's instability warnings,
        non-finite or exploding state, a teleported torso).
        """
        m, d = self.model, self.data
        if self._pending:  # command_delay_ticks > 0: the FIFO's oldest target drives the servos
            self._pending.append(self._target.copy())
            self._applied = self._pending.popleft()
            d.ctrl[:] = self._applied[self._act_index]
        n = self.cfg.substeps
        opt = m.opt
        flags = opt.disableflags
        opt.disableflags = flags | _SENSOR_BIT
        first = mujoco.mj_step if self._viewer is not None else mujoco.mj_step2
        period_zmp = np.empty((n + 1, 2))
        push_each = False
        if self._disturbances:
            t0 = d.time
            t1 = t0 + self.cfg.control_dt - 0.5 * self.cfg.physics_dt
            push_each = any(p.changes_within(t0, t1) for p in self._disturbances)
            if not push_each:
                self._apply_pushes(t0)
        try:
            for j in range(n):
                if push_each:
                    self._apply_pushes(d.time)
                (first if j == 0 else mujoco.mj_step)(m, d)
                # the contact wrench of the state this physics step started from (under this
                # period's targets); rnePostConstraint writes cfrc_ext only, not the state
                mujoco.mj_rnePostConstraint(m, d)
                period_zmp[j] = self._contact_zmp_xy()
        finally:
            opt.disableflags = flags
        mujoco.mj_forward(m, d)  # derived quantities (contacts, sensors) of the new state
        period_zmp[n] = self._contact_zmp_xy()
        self._period_zmp = period_zmp
        self._tick += 1
        self._health.check(self.time, d.qpos, d.qvel, d.xpos[self._torso], self._warning_counts())
        self._capture()
        if not self._fallen and self._is_fallen():
            self._fallen = True
            self._fall_time = self.time
        if self._viewer is not None and self._viewer.is_running():
            self._viewer.sync()
            ahead = self.time - (time.perf_counter() - self._viewer_start)
            if ahead > 0:  # with a viewer, run at real time
                time.sleep(ahead)

    def read(self) -> SensorFrame:
        """Sensors under the configured profile (``SensorConfig.profile``)."""
        if self._frame is None:
            self._frame = self._derive(self._raw)
        return self._frame

    def read_ideal(self) -> SensorFrame:
        """Sensors without delay, bias or noise (simulation only)."""
        if self._ideal_frame is None:
            self._ideal_frame = self._derive(self._raw_ideal)
        return self._ideal_frame

    # --------------------------------------------------------- ground truth
    def truth(self) -> GroundTruth:
        """Simulation-only truths of the current tick (world frame)."""
        m, d = self.model, self.data
        mujoco.mj_subtreeVel(m, d)
        force, moment = self._foot_wrenches()  # (2, 3) each, moments about the foot origins
        pos = d.site_xpos[self._sole_ids]  # (2, 3) copies (fancy indexing)
        rot = d.site_xmat[self._sole_ids].reshape(2, 3, 3)
        cops = [cop_from_wrench(force[k] @ rot[k], moment[k] @ rot[k])[0] for k in range(2)]
        # the period's last sample is this state's (step() took it after mj_forward)
        zx, zy = self._period_zmp[-1] if self._period_zmp is not None else self._contact_zmp_xy()
        in_contact = math.isfinite(zx)
        zmp = np.array([zx, zy, 0.0]) if in_contact else np.full(3, np.nan)
        return GroundTruth(
            t=self.time,
            q=d.qpos[self._qadr].copy(),
            com=d.subtree_com[self._torso].copy(),
            com_vel=d.subtree_linvel[self._torso].copy(),
            zmp=zmp,
            in_contact=bool(in_contact),
            cop_left=cops[0],
            cop_right=cops[1],
            force_left=force[0].copy(),
            force_right=force[1].copy(),
            torso_pos=d.xpos[self._torso].copy(),
            torso_rot=d.xmat[self._torso].reshape(3, 3).copy(),
            foot_pos_left=pos[0],
            foot_pos_right=pos[1],
            foot_rot_left=rot[0],
            foot_rot_right=rot[1],
            fsr_zmp_bias=self._combined_bias(d.site_xmat),
            zmp_period=self._period_zmp,
        )

    def torso_tilt(self) -> float:
        """Angle between the torso's z axis and the vertical [rad]."""
        return float(math.acos(min(1.0, max(-1.0, self.data.xmat[self._torso][8]))))

    # -------------------------------------------------------------- viewing
    def video_writer(self, path):
        """An MP4 of this robot at ``path`` (:class:`~zmpwalk.sim.mujoco.video.VideoWriter`)."""
        from zmpwalk.sim.mujoco.video import VideoWriter

        return VideoWriter(path)

    def render_frame(self, width: int = 640, height: int = 480) -> np.ndarray:
        """An RGB image (height, width, 3) from a camera following the torso (offscreen;
        set ``MUJOCO_GL=egl`` when headless; :class:`~zmpwalk.sim.mujoco.video.TorsoCamera`)."""
        if self._renderer is None:
            from zmpwalk.sim.mujoco.video import TorsoCamera

            self._renderer = TorsoCamera(self.model, self.data, self._torso)
        return self._renderer.render(width, height)

    def open_viewer(self, key_callback=None) -> bool:
        """Open the passive ``mujoco.viewer`` if a display exists; returns whether it opened.

        ``key_callback(keycode)`` receives the viewer's key presses (GLFW key codes)."""
        if not has_display():
            print("zmpwalk: no display for the viewer, running headless", file=sys.stderr)
            return False
        import mujoco.viewer

        self._viewer = mujoco.viewer.launch_passive(
            self.model, self.data, key_callback=key_callback
        )
        self._viewer_start = time.perf_counter() - self.time
        return True

    def __enter__(self) -> MujocoNao:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Release the renderer and the viewer."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None

    # ------------------------------------------------------------ internals
    def _warning_counts(self) -> dict[str, int]:
        w = self.data.warning
        return {name: int(w[i].number) for name, i in UNSTABLE_WARNINGS.items()}

    def _apply_pushes(self, t: float) -> None:
        total = np.zeros(3)
        for p in self._disturbances:
            if p.active(t):
                total += p.force
        self.data.xfrc_applied[self._torso, :3] = total

    def _is_fallen(self) -> bool:
        d = self.data
        return (
            d.xpos[self._torso, 2] < self.cfg.fall_height
            or math.acos(min(1.0, max(-1.0, d.xmat[self._torso, 8]))) > self.cfg.fall_tilt
        )

    def _contact_zmp_xy(self) -> tuple[float, float]:
        """ZMP (x, y) on z = 0 of the feet's summed contact wrench in ``cfrc_ext`` (about the
        tree's CoM ``c``: the moment about the origin is ``M_c + c x F``), NaN without contact."""
        ext = self._ankle_ext  # views into MjData, fetched once (each attribute access wraps)
        mx, my, _, fx, fy, fz = (ext[0] + ext[1]).tolist()
        if fz <= 0.0:
            return math.nan, math.nan
        cx, cy, cz = self._tree_com.tolist()
        return -(my + cz * fx - cx * fz) / fz, (mx + cy * fz - cz * fy) / fz

    def _foot_wrenches(self) -> tuple[np.ndarray, np.ndarray]:
        """Resultant ground force ON each foot (2, 3) and its moment (2, 3) about the foot-frame
        origin, world coordinates, from MuJoCo's ``cfrc_ext`` (the external wrench on the ankle
        bodies = their contact forces; the feet get no ``xfrc_applied``) about the tree's CoM."""
        d = self.data
        ext = d.cfrc_ext[self._ankle_bodies]
        force = ext[:, 3:]
        r = d.subtree_com[self._torso] - d.site_xpos[self._sole_ids]
        moment = ext[:, :3] + np.stack(
            [
                r[:, 1] * force[:, 2] - r[:, 2] * force[:, 1],
                r[:, 2] * force[:, 0] - r[:, 0] * force[:, 2],
                r[:, 0] * force[:, 1] - r[:, 1] * force[:, 0],
            ],
            axis=1,
        )
        return force, moment

    def _capture(self) -> None:
        """Ideal readings of the current state, fed through the sensor model.

        Per foot: the contact wrench on the ankle body (``cfrc_ext``, about the tree's CoM)
        moved to the sole frame, ``f_local = R^T f``, ``m_local = R^T (m + r x f)``, the CoP
        ``(-m_y, m_x) / f_z`` distributed onto the 4 FSRs (scalar arithmetic: 3-vectors).
        """
        d = self.data
        ext, sole_pos, sole_rot = d.cfrc_ext, d.site_xpos, d.site_xmat
        cx, cy, cz = d.subtree_com[self._torso].tolist()
        fsr = []
        for k in range(2):
            site = self._sole_list[k]
            mx, my, mz, fx, fy, fz = ext[self._ankle_list[k]].tolist()
            px, py, pz = sole_pos[site].tolist()
            rx, ry, rz = cx - px, cy - py, cz - pz
            mx += ry * fz - rz * fy
            my += rz * fx - rx * fz
            mz += rx * fy - ry * fx
            r0, r1, r2, r3, r4, r5, r6, r7, r8 = sole_rot[site].tolist()
            fz_local = r2 * fx + r5 * fy + r8 * fz
            if fz_local > 0.0:
                mx_local = r0 * mx + r3 * my + r6 * mz
                my_local = r1 * mx + r4 * my + r7 * mz
                fsr.append(self._fsr_layouts[k].distribute(
                    fz_local, -my_local / fz_local, mx_local / fz_local))
            else:
                fsr.append(np.zeros(4))
        sd = d.sensordata.copy()
        acc, gyro, quat = self._sens_slices
        self._raw_ideal = RawReadings(
            t=self.time,
            q=d.qpos[self._qsel].copy(),
            fsr_left=fsr[0],
            fsr_right=fsr[1],
            imu_acc=sd[acc],
            imu_gyro=sd[gyro],
            imu_quat=sd[quat],
        )
        self._raw = self._sensor_model.apply(self._raw_ideal)
        self._frame = None
        self._ideal_frame = None

    def _combined_bias(self, sole_rot: np.ndarray) -> np.ndarray:
        """(2,) world-frame bias of the combined FSR ZMP of the latest capture: the feet's applied
        CoP shifts (:attr:`SensorModel.applied_bias`) rotated into the world and load-weighted
        (the bias leaves each foot's load unchanged). Only :meth:`truth` needs it, so the
        control path (:meth:`read`) does not pay for it."""
        shift = self._sensor_model.applied_bias
        raw = self._raw_ideal
        loads = (float(raw.fsr_left.sum()), float(raw.fsr_right.sum()))
        total = loads[0] + loads[1]
        if total <= 0.0 or not shift.any():
            return np.zeros(2)
        out = np.zeros(2)
        for k in range(2):
            rot = sole_rot[self._sole_list[k]].reshape(3, 3)
            out += loads[k] * (rot[:2, :2] @ shift[k])
        return out / total

    def _derive(self, raw: RawReadings) -> SensorFrame:
        """Foot CoPs, measured foot poses (encoders + IMU orientation) and combined ZMP."""
        m, kin = self.model, self._kin
        qpos = kin.qpos
        qpos[0:3] = 0.0
        qpos[3:7] = raw.imu_quat
        qpos[self._qsel] = raw.q
        mujoco.mj_kinematics(m, kin)
        threshold = max(self.sensor_cfg.min_foot_load, 0.0)
        fsr = (raw.fsr_left, raw.fsr_right)
        pos = kin.site_xpos[self._sole_ids]  # (2, 3), a copy
        rot = kin.site_xmat[self._sole_ids].reshape(2, 3, 3)
        pos_l = pos.tolist()
        rot_l = rot.tolist()
        loads = [0.0, 0.0]
        cops = [self._zero2, self._zero2]
        wx = wy = wz = 0.0
        total = 0.0
        loaded = False
        for k in range(2):
            f = fsr[k].tolist()
            load = loads[k] = sum(f)
            if load > threshold:
                xs, ys = self._fsr_lists[k]
                cop_x = (f[0] * xs[0] + f[1] * xs[1] + f[2] * xs[2] + f[3] * xs[3]) / load
                cop_y = (f[0] * ys[0] + f[1] * ys[1] + f[2] * ys[2] + f[3] * ys[3]) / load
                cops[k] = np.array((cop_x, cop_y))
                (a0, a1, _), (a3, a4, _), (a6, a7, _) = rot_l[k]
                px, py, pz = pos_l[k]
                wx += (px + a0 * cop_x + a1 * cop_y) * load
                wy += (py + a3 * cop_x + a4 * cop_y) * load
                wz += (pz + a6 * cop_x + a7 * cop_y) * load
                total += load
                loaded = True
        if loaded:
            zmp = np.array((wx / total, wy / total, wz / total))
        else:
            zmp = np.array([0.0, 0.0, 0.5 * (pos_l[0][2] + pos_l[1][2])])
        imu_rot = kin.xmat[self._torso].reshape(3, 3).copy()
        return SensorFrame(
            t=raw.t,
            q=raw.q,
            fsr_left=fsr[0],
            fsr_right=fsr[1],
            load_left=loads[0],
            load_right=loads[1],
            cop_left=cops[0],
            cop_right=cops[1],
            zmp=zmp,
            foot_pos_left=pos[0],
            foot_pos_right=pos[1],
            foot_rot_left=rot[0],
            foot_rot_right=rot[1],
            imu_acc=raw.imu_acc,
            imu_gyro=raw.imu_gyro,
            imu_rot=imu_rot,
        )
