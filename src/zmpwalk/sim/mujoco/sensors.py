"""Force-sensitive resistors, centre of pressure and the realistic sensor model.

Pure maths first:

- :func:`contact_cop`: the centre of pressure of a set of contact forces on a plane (the point of
  the plane where the resultant's moment has no tangential component): ``x = -M_y / F_z``,
  ``y = M_x / F_z`` with the moment about the plane's origin.
- :func:`distribute_to_fsrs`: the load of a foot on its 4 FSRs. The sole is modelled as a rigid
  plate on 4 equal, compression-only springs (the FSRs): the forces minimise the elastic energy
  ``sum f_i^2`` subject to equilibrium (total force and CoP) and ``f_i >= 0``. Without the bound
  the solution is the minimum-norm one, ``f = A^+ w`` (a planar deflection ``f_i = a + b x_i + c
  y_i``); if that has a negative force (CoP close to or beyond the FSRs' hull), a non-negative
  least-squares solve takes over, so a CoP outside the hull is read on the hull's boundary,
  as a real FSR foot would. :class:`FsrLayout` precomputes the (constant) matrices of one
  foot for the hot path: the minimum-norm solution is then four scalar dot products, and the
  fallback is :func:`scipy.optimize.nnls` (Lawson-Hanson) on the precomputed scaled matrix.
- :func:`fsr_cop`: the CoP implied by 4 FSR forces, ``sum f_i p_i / sum f_i``.

Then :class:`SensorModel`, the stateful corruption of the ideal readings (paper section VI):
per-foot ZMP bias, FSR delay of ``d`` samples, Gaussian noise on FSRs, encoders and IMU.
"""

from __future__ import annotations

import collections
import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import nnls

from zmpwalk.config.sim import SensorConfig
from zmpwalk.nao import description as nao

__all__ = [
    "contact_cop",
    "cop_from_wrench",
    "fsr_matrix",
    "distribute_to_fsrs",
    "FsrLayout",
    "fsr_cop",
    "FSR_XY_IN_FOOT",
    "RawReadings",
    "SensorModel",
]

_MOMENT_SCALE = 0.05  # [m]: weights moment rows against the force row in the NNLS fallback
_INV_MOMENT_SCALE = 1.0 / _MOMENT_SCALE
_ROW_SCALE = np.array([1.0, _INV_MOMENT_SCALE, _INV_MOMENT_SCALE])


def _fsr_xy_in_foot(side: str) -> np.ndarray:
    xy = nao.FSR_POSITIONS[side][:, :2] - nao.SOLE_OFFSET_IN_ANKLE[side][:2]
    xy.setflags(write=False)
    return xy


FSR_XY_IN_FOOT = {side: _fsr_xy_in_foot(side) for side in ("left", "right")}
"""FSR positions (4, 2) in each foot frame (origin at the sole centre, on the sole plane)."""


def contact_cop(points: np.ndarray, forces: np.ndarray) -> tuple[np.ndarray, float]:
    """Centre of pressure on the plane z = 0 of the frame the contacts are given in.

    ``points`` (n, 3) and ``forces`` (n, 3) in the same frame (forces acting on the foot). Returns
    ``(cop_xy, fz)``; ``cop_xy`` is NaN if the normal force ``fz`` is not positive.
    """
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    forces = np.asarray(forces, dtype=float).reshape(-1, 3)
    if points.shape != forces.shape:
        raise ValueError(f"points {points.shape} and forces {forces.shape} must have equal shapes")
    fz = float(forces[:, 2].sum())
    if fz <= 0.0:
        return np.full(2, np.nan), fz
    x, y, z = points.T
    moment_x = float(np.dot(y, forces[:, 2]) - np.dot(z, forces[:, 1]))
    moment_y = float(np.dot(z, forces[:, 0]) - np.dot(x, forces[:, 2]))
    return np.array([-moment_y / fz, moment_x / fz]), fz


def cop_from_wrench(force: np.ndarray, moment: np.ndarray) -> tuple[np.ndarray, float]:
    """CoP on the plane z = 0 of a resultant ``force`` (3,) and ``moment`` (3,) about the origin:
    ``(-M_y / F_z, M_x / F_z)``, NaN if ``F_z <= 0``; returns ``(cop_xy, F_z)``."""
    fz = float(force[2])
    if fz <= 0.0:
        return np.full(2, np.nan), fz
    return np.array([-moment[1] / fz, moment[0] / fz]), fz


def fsr_matrix(fsr_xy: np.ndarray) -> np.ndarray:
    """Equilibrium matrix ``A`` (3, 4): ``A f = (F, F cop_x, F cop_y)``."""
    fsr_xy = np.asarray(fsr_xy, dtype=float)
    return np.vstack([np.ones(len(fsr_xy)), fsr_xy[:, 0], fsr_xy[:, 1]])


def distribute_to_fsrs(
    fz: float, cop_xy: np.ndarray, fsr_xy: np.ndarray, pinv: np.ndarray | None = None
) -> np.ndarray:
    """Forces (4,) [N] on the FSRs at ``fsr_xy`` (4, 2) carrying ``fz`` [N] at ``cop_xy``.

    ``pinv`` is ``np.linalg.pinv(fsr_matrix(fsr_xy))``. On hot paths use a :class:`FsrLayout`
    (everything precomputed, same result).
    """
    if fz <= 0.0:
        return np.zeros(len(fsr_xy))
    if pinv is None:
        pinv = np.linalg.pinv(fsr_matrix(fsr_xy))
    return _distribute(float(fz), float(cop_xy[0]), float(cop_xy[1]), pinv.tolist(), fsr_xy)


def _distribute(fz: float, cop_x: float, cop_y: float, pinv: list[list[float]],
                fsr_xy: np.ndarray, a_scaled: np.ndarray | None = None) -> np.ndarray:
    """:func:`distribute_to_fsrs` for ``fz > 0`` with the pseudo-inverse as nested lists and,
    if given, the row-scaled equilibrium matrix of the NNLS fallback."""
    mx, my = fz * cop_x, fz * cop_y
    forces = [p0 * fz + p1 * mx + p2 * my for p0, p1, p2 in pinv]  # f = A^+ w
    if min(forces) >= 0.0:
        return np.array(forces)
    if a_scaled is None:
        a_scaled = np.ascontiguousarray(fsr_matrix(fsr_xy) * _ROW_SCALE[:, None])
    wrench = np.array([fz, mx * _INV_MOMENT_SCALE, my * _INV_MOMENT_SCALE])
    return nnls(a_scaled, wrench)[0]


class FsrLayout:
    """One foot's FSRs at ``fsr_xy`` (4, 2) with :func:`distribute_to_fsrs`' matrices
    precomputed (the pseudo-inverse and the NNLS fallback's scaled matrix are constant)."""

    def __init__(self, fsr_xy: np.ndarray):
        xy = np.array(fsr_xy, dtype=float)
        if xy.ndim != 2 or xy.shape[1] != 2 or len(xy) < 3 or not np.all(np.isfinite(xy)):
            raise ValueError(f"fsr_xy must be finite (n >= 3, 2) positions, got {fsr_xy!r}")
        xy.setflags(write=False)
        self.fsr_xy = xy
        a = fsr_matrix(xy)
        self.pinv = np.linalg.pinv(a)
        self._pinv_rows = self.pinv.tolist()
        self._a_scaled = np.ascontiguousarray(a * _ROW_SCALE[:, None])
        self._xs = xy[:, 0].tolist()
        self._ys = xy[:, 1].tolist()

    def distribute(self, fz: float, cop_x: float, cop_y: float) -> np.ndarray:
        """``distribute_to_fsrs(fz, (cop_x, cop_y), fsr_xy)`` (floats in, forces (n,) out)."""
        if fz <= 0.0:
            return np.zeros(len(self._xs))
        return _distribute(fz, cop_x, cop_y, self._pinv_rows, self.fsr_xy, self._a_scaled)

    def cop(self, forces: list[float]) -> tuple[float, float, float]:
        """``(cop_x, cop_y, load)`` of FSR ``forces`` (a list of floats), ``load = sum f``;
        the CoP is ``sum f_i p_i / load`` (NaN if ``load`` is 0)."""
        load = sum(forces)
        if load == 0.0:
            return math.nan, math.nan, load
        cx = sum(f * x for f, x in zip(forces, self._xs, strict=True)) / load
        cy = sum(f * y for f, y in zip(forces, self._ys, strict=True)) / load
        return cx, cy, load


def fsr_cop(
    forces: np.ndarray, fsr_xy: np.ndarray, min_load: float = 0.0
) -> tuple[np.ndarray, float]:
    """CoP (2,) implied by FSR ``forces`` (4,) at ``fsr_xy`` (4, 2), and the load ``sum f``.

    Below ``min_load`` the CoP is reported at the foot frame's origin (0, 0).
    """
    load = float(np.sum(forces))
    if load <= max(min_load, 0.0):
        return np.zeros(2), load
    return (forces @ fsr_xy) / load, load


@dataclass(frozen=True, slots=True)
class RawReadings:
    """Raw sensor values of one control tick (before any derived quantity).

    ``q`` (26,) encoders [rad] in ``JOINT_NAMES`` order; ``fsr_left``/``fsr_right`` (4,) [N] in
    ``FSR_NAMES`` order; ``imu_acc`` (3,) [m/s^2] (specific force, torso IMU frame), ``imu_gyro``
    (3,) [rad/s] (IMU frame), ``imu_quat`` (4,) (w, x, y, z), IMU frame to world.
    """

    t: float
    q: np.ndarray
    fsr_left: np.ndarray
    fsr_right: np.ndarray
    imu_acc: np.ndarray
    imu_gyro: np.ndarray
    imu_quat: np.ndarray


class SensorModel:
    """Turns ideal :class:`RawReadings` into those of the configured profile (stateful).

    ``realistic``, in this order: each foot's FSR forces are changed so that the CoP they imply
    moves by the foot's ZMP bias (``zmp_bias_left``/``_right``, in the foot frame; the total load
    is unchanged; see :meth:`_biased`), then delayed by ``fsr_delay_samples`` ticks (the buffer
    starts filled with the first reading), then get Gaussian noise of ``fsr_noise_std``
    (clipped at 0 N: FSRs only read compression). Encoders, gyro and accelerometer get Gaussian
    noise; the orientation is ideal.
    ``ideal`` passes readings through unchanged.
    """

    def __init__(self, cfg: SensorConfig | None = None):
        self.cfg = SensorConfig() if cfg is None else cfg
        self.realistic = self.cfg.profile == "realistic"
        self._rng = np.random.default_rng(self.cfg.seed)
        self._fsr_xy = (FSR_XY_IN_FOOT["left"], FSR_XY_IN_FOOT["right"])
        self._layouts = tuple(FsrLayout(xy) for xy in self._fsr_xy)
        self._bias = (
            tuple(float(v) for v in self.cfg.zmp_bias_left),
            tuple(float(v) for v in self.cfg.zmp_bias_right),
        )
        self._buffer: collections.deque = collections.deque(maxlen=self.cfg.fsr_delay_samples + 1)
        self._applied = np.zeros((2, 2))
        n_q = len(nao.JOINT_NAMES)
        self._noise_std = np.concatenate(
            [
                np.full(n_q, self.cfg.encoder_noise_std),
                np.full(8, self.cfg.fsr_noise_std),
                np.full(3, self.cfg.acc_noise_std),
                np.full(3, self.cfg.gyro_noise_std),
            ]
        )
        self._slices = (
            slice(0, n_q),
            slice(n_q, n_q + 8),
            slice(n_q + 8, n_q + 11),
            slice(n_q + 11, n_q + 14),
        )

    def reset(self) -> None:
        """Forget the delay line (the next reading refills it) and restart the noise."""
        self._buffer.clear()
        self._applied[:] = 0.0
        self._rng = np.random.default_rng(self.cfg.seed)

    @property
    def applied_bias(self) -> np.ndarray:
        """(2, 2) CoP shift [m] that the bias really put on the latest reading, per foot (left,
        right) in its foot frame, before the delay line: the configured bias, less where the
        biased CoP left the FSRs' hull (the forces cannot express a CoP outside it); zeros for an
        unloaded foot and for the ``ideal`` profile. Simulation truth, for judging the bias
        estimate (eq. 39)."""
        return self._applied.copy()

    def _biased(self, forces: np.ndarray) -> np.ndarray:
        """(2, 4) FSR forces of the same loads with each foot's CoP moved by its bias (the
        loads re-distributed onto the FSRs: exact while the biased CoP is within their hull)."""
        out = np.empty_like(forces)
        applied = self._applied
        for k in range(2):
            layout = self._layouts[k]
            cop_x, cop_y, load = layout.cop(forces[k].tolist())
            if load <= 0.0:
                out[k] = forces[k]
                applied[k] = 0.0
                continue
            bx, by = self._bias[k]
            out[k] = biased = layout.distribute(load, cop_x + bx, cop_y + by)
            new_x, new_y, _ = layout.cop(biased.tolist())
            applied[k, 0] = new_x - cop_x
            applied[k, 1] = new_y - cop_y
        return out

    def apply(self, raw: RawReadings) -> RawReadings:
        """The reading of this tick under the profile (call once per control tick)."""
        if not self.realistic:
            return raw
        biased = self._biased(np.stack([raw.fsr_left, raw.fsr_right]))
        if not self._buffer:
            self._buffer.extend([biased] * self._buffer.maxlen)
        else:
            self._buffer.append(biased)
        noise = self._rng.standard_normal(self._noise_std.size) * self._noise_std
        sq, sf, sa, sg = self._slices
        fsr = self._buffer[0] + noise[sf].reshape(2, 4)
        np.maximum(fsr, 0.0, out=fsr)
        return RawReadings(
            t=raw.t,
            q=raw.q + noise[sq],
            fsr_left=fsr[0],
            fsr_right=fsr[1],
            imu_acc=raw.imu_acc + noise[sa],
            imu_gyro=raw.imu_gyro + noise[sg],
            imu_quat=raw.imu_quat,
        )
