"""The walking run the controller and QP benchmarks replay, and the QPs built from it.

:func:`record_walking_run` runs the constrained Laguerre LMPC (exact solver, the paper's sizes:
Np = 100, N = 15 per axis, alpha = 0.8, 2 Np = 200 two-sided rows = the paper's 400 one-sided
rows, eq. 29) in closed loop on the model-level Cart-and-Table simulator over the walking scenario
of the penalty-vs-exact study (:func:`zmpwalk.sim.scenarios.gap_scenario`: 14 turning steps
and a push every 0.4-0.6 s), and records every tick's input: the states of both axes, the
reference and orientation windows. Replaying those inputs to a fresh controller reproduces the
same QPs tick by tick (a QP depends only on ``x(k)``, ``x(k-1)``, the windows), so every
controller and solver is timed on the same problems.

The QPs are rebuilt here from the prediction model (eqs. 17-29) rather than read back from the
controller, which also gives the *conventional* LMPC of the same plant: the input increments
over the whole horizon as variables, ``Delta U = [Delta u(k), ..., Delta u(k+Np-1)]`` per axis
(2 Np = 200 variables), with the predicted ZMP ``Z = T x_e + Phi_conv Delta U`` where
``Phi_conv`` is the Np x Np lower-triangular matrix of the impulse responses
``c_e^T A_e^(m-1-i) b_e`` of the embedded-integrator model. The Laguerre prediction is its
restriction ``Phi = Phi_conv L`` with ``L`` the stacked ``L(i)^T`` (eq. 20); the conventional
QP has the same cost form ``||Z_ref - Z||^2 + r ||Delta U||^2`` (the Laguerre functions are
orthonormal, so ``r ||eta||^2`` is the matching weight) and the same rectangle rows.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from zmpwalk.control.config import LMPCConfig
from zmpwalk.control.constrained_lmpc import ConstrainedLaguerreMPC
from zmpwalk.control.laguerre import LaguerreBasis
from zmpwalk.control.lmpc import embedded_integrator, prediction_matrices
from zmpwalk.model.cart_table import CartTable
from zmpwalk.sim import CartTableSim, reference_window

__all__ = [
    "WalkingRun",
    "QPSet",
    "record_walking_run",
    "conventional_prediction",
    "zmp_offsets",
    "hessian",
    "linear_term",
    "rectangle_rows",
    "rectangle_bounds",
]


# ---------------------------------------------------------------- pure QP construction (eqs. 25-29)
def conventional_prediction(ae: np.ndarray, be: np.ndarray, ce: np.ndarray, horizon: int):
    """``Phi_conv`` (horizon x horizon): ``Phi_conv[m-1, i] = c_e^T A_e^(m-1-i) b_e`` for ``i < m``.

    The predicted ZMP at ``k+m`` of the embedded-integrator model (eqs. 17-18) for input increments
    ``Delta u(k+i)``, ``i = 0..horizon-1``.
    """
    impulse = np.empty(horizon)
    v = np.array(be, dtype=float)
    for j in range(horizon):
        impulse[j] = ce @ v
        v = ae @ v
    phi = np.zeros((horizon, horizon))
    for m in range(horizon):
        phi[m, : m + 1] = impulse[m::-1]
    return phi


def zmp_offsets(t_rows: np.ndarray, c: np.ndarray, x, x_prev, zref_x, zref_y) -> np.ndarray:
    """``d = T x_e - Z_ref`` (2, Np), both axes, ``x_e = [x(k) - x(k-1); c^T x(k)]`` (eqs. 17, 25).

    ``x``, ``x_prev``: (2, 3) states at ``k`` and ``k-1``; ``zref_*``: windows of length Np + 1
    (index 0, the current sample, does not enter the cost).
    """
    x = np.asarray(x, float)
    xe = np.hstack([x - np.asarray(x_prev, float), (x @ c)[:, None]])  # (2, 4)
    d = xe @ t_rows.T
    d[0] -= zref_x[1:]
    d[1] -= zref_y[1:]
    return d


def hessian(phi: np.ndarray, r: float) -> np.ndarray:
    """``H = blkdiag(Phi^T Phi + r I, Phi^T Phi + r I)`` of the paper's form ``v^T H v + f^T v``
    (eq. 28)."""
    nv = phi.shape[1]
    h_axis = phi.T @ phi + r * np.eye(nv)
    h = np.zeros((2 * nv, 2 * nv))
    h[:nv, :nv] = h_axis
    h[nv:, nv:] = h_axis
    return h


def linear_term(phi: np.ndarray, d: np.ndarray) -> np.ndarray:
    """``f = [2 Phi^T d_x; 2 Phi^T d_y]`` (eq. 28)."""
    return (2.0 * (d @ phi)).reshape(-1)


def rectangle_rows(phi: np.ndarray, theta_future: np.ndarray) -> np.ndarray:
    """Two-sided rows ``[E Phi, F Phi; -F Phi, E Phi]``, ``E = diag(cos)``, ``F = diag(sin)`` of the
    orientation window ``theta(k+1..k+Np)`` (eq. 29): the ZMP error in the support frame."""
    cs, sn = np.cos(theta_future)[:, None], np.sin(theta_future)[:, None]
    return np.block([[cs * phi, sn * phi], [-sn * phi, cs * phi]])


def rectangle_bounds(
    d: np.ndarray, theta_future: np.ndarray, half
) -> tuple[np.ndarray, np.ndarray]:
    """``(upper, lower)`` of ``lower <= A v <= upper`` for the ZMP error ``d + Phi v`` to stay in
    the rectangle of half sides ``half = (sx/2, sy/2)`` (eq. 29)."""
    cs, sn = np.cos(theta_future), np.sin(theta_future)
    off = np.concatenate([cs * d[0] + sn * d[1], -sn * d[0] + cs * d[1]])
    hv = np.repeat(np.asarray(half, float), len(theta_future))
    return hv - off, -hv - off


# ------------------------------------------------------------------------------ the walking run
@dataclass(frozen=True)
class WalkingRun:
    """Inputs of every tick of the recorded run and the exact controller's outcome.

    ``states`` (n, 2, 3) ``[c, c_dot, c_ddot]`` of x and y; ``zref_x``, ``zref_y``, ``theta``
    (n, Np + 1) windows; ``d`` (n, 2, Np) ``T x_e - Z_ref``; ``solved`` (n,) the unconstrained
    optimum violated a row (a QP was needed); ``active`` (n,) rows at a bound at the exact optimum;
    ``n_active`` (n,); ``cost`` (n,) the exact controller's horizon cost.
    """

    states: np.ndarray
    zref_x: np.ndarray
    zref_y: np.ndarray
    theta: np.ndarray
    d: np.ndarray
    solved: np.ndarray
    active: np.ndarray
    n_active: np.ndarray
    cost: np.ndarray
    statuses: dict
    description: str

    @property
    def n_ticks(self) -> int:
        return len(self.states)

    @property
    def orientation_changes(self) -> int:
        """Ticks whose orientation window ``theta(k+1..k+Np)`` differs from the previous tick's
        (the constraint matrix changes with it)."""
        future = self.theta[:, 1:]
        return int(np.count_nonzero(np.any(future[1:] != future[:-1], axis=1)))


class QPSet:
    """The QPs of a :class:`WalkingRun` for one parametrisation of the input.

    ``QPSet.laguerre(...)``: ``eta`` (2 N variables, eq. 28); ``QPSet.conventional(...)``: the
    increments over the horizon (2 Np variables). ``qp(k)`` returns ``(f, A, upper, lower)`` of
    tick ``k`` (``A`` is cached per orientation window: it changes only with ``theta``) and
    ``constant(k)`` the cost's constant ``||d||^2`` (horizon cost = objective + constant).
    """

    def __init__(self, run: WalkingRun, phi: np.ndarray, r: float, half, label: str):
        self.run = run
        self.phi = phi
        self.H = hessian(phi, r)
        self.half = tuple(float(h) for h in half)
        self.label = label
        self._a_key: bytes | None = None
        self._a: np.ndarray | None = None
        self.a_builds = 0

    @classmethod
    def laguerre(cls, run: WalkingRun, cfg: LMPCConfig | None = None, model=None) -> QPSet:
        cfg = cfg or LMPCConfig()
        model = model or CartTable()
        ae, be, ce = embedded_integrator(model)
        _, phi = prediction_matrices(ae, be, ce, LaguerreBasis(cfg.alpha, cfg.n), cfg.horizon)
        half = (cfg.foot_size[0] / 2, cfg.foot_size[1] / 2)
        return cls(run, phi, cfg.r, half, f"Laguerre LMPC, {2 * cfg.n} variables")

    @classmethod
    def conventional(cls, run: WalkingRun, cfg: LMPCConfig | None = None, model=None) -> QPSet:
        cfg = cfg or LMPCConfig()
        model = model or CartTable()
        phi = conventional_prediction(*embedded_integrator(model), cfg.horizon)
        half = (cfg.foot_size[0] / 2, cfg.foot_size[1] / 2)
        return cls(run, phi, cfg.r, half, f"conventional LMPC, {2 * cfg.horizon} variables")

    @property
    def n_variables(self) -> int:
        return self.H.shape[0]

    def rows(self, k: int) -> tuple[np.ndarray, bool]:
        """``(A, changed)``: the rows of tick ``k`` and whether they differ from the last call's."""
        theta = self.run.theta[k, 1:]
        key = theta.tobytes()
        if key == self._a_key:
            return self._a, False
        self._a = rectangle_rows(self.phi, theta)
        self._a_key = key
        self.a_builds += 1
        return self._a, True

    def qp(self, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        d = self.run.d[k]
        a, _ = self.rows(k)
        upper, lower = rectangle_bounds(d, self.run.theta[k, 1:], self.half)
        return linear_term(self.phi, d), a, upper, lower

    def constant(self, k: int) -> float:
        d = self.run.d[k]
        return float(np.sum(d * d))


#: the turn per step of the study's scenario [rad]
STUDY_TURN = 0.08


def record_walking_run(
    n_ticks: int | None = None,
    cfg: LMPCConfig | None = None,
    check: bool = True,
    turn: float = STUDY_TURN,
) -> WalkingRun:
    """Run the exact constrained LMPC over the study's walking scenario and record each tick.

    ``n_ticks``: stop after this many ticks (``None``: the whole scenario, 960 ticks).
    ``check``: verify that the QP rebuilt here from the prediction model equals the controller's
    own (``ConstrainedLaguerreMPC.last_qp``) at every tick; raises ``RuntimeError`` otherwise.
    ``turn``: turn per step [rad]; the study's 0.08 by default, 0 for a straight walk (same
    steps, same pushes: the constraint matrix then never changes).
    """
    from zmpwalk.sim.scenarios import gap_scenario, walking_reference

    cfg = cfg or LMPCConfig()
    if cfg.solver != "exact":
        raise ValueError(
            f"the run is recorded with the exact solver, got cfg.solver={cfg.solver!r}"
        )
    ref, pushes = gap_scenario()
    if turn != STUDY_TURN:
        ref = walking_reference(n_steps=14, turn=float(turn))
    model = CartTable()
    ctrl = ConstrainedLaguerreMPC.from_config(model, cfg)
    sim = CartTableSim(model, disturbances=pushes)
    n = len(ref.zmp) if n_ticks is None else min(int(n_ticks), len(ref.zmp))
    if n < 2:
        raise ValueError(f"n_ticks must be >= 2, got {n_ticks!r}")
    np_ = cfg.horizon
    states = np.empty((n, 2, 3))
    windows = np.empty((3, n, np_ + 1))
    d = np.empty((n, 2, np_))
    solved = np.zeros(n, dtype=bool)
    n_active = np.zeros(n, dtype=int)
    cost = np.empty(n)
    statuses: dict[str, int] = {}
    c = np.asarray(model.c, float)
    a_inv = np.linalg.inv(model.A)
    x_prev = None
    half = (cfg.foot_size[0] / 2, cfg.foot_size[1] / 2)
    for k in range(n):
        x = sim.state.copy()
        states[k] = x
        for i, series in enumerate((ref.zmp[:, 0], ref.zmp[:, 1], ref.theta)):
            windows[i, k] = reference_window(series, k, np_ + 1)
        u = ctrl.step(x[0], x[1], windows[0, k], windows[1, k], windows[2, k])
        sol = ctrl.last_solution
        solved[k] = sol.qp_status is not None
        n_active[k] = sol.n_active
        cost[k] = sol.cost
        statuses[sol.status] = statuses.get(sol.status, 0) + 1
        d[k] = zmp_offsets(
            ctrl.T, c, x, x @ a_inv.T if x_prev is None else x_prev, windows[0, k], windows[1, k]
        )
        if check:
            _check_against_controller(ctrl, d[k], windows[2, k, 1:], half, k)
        x_prev = x
        sim.step(u)
    return WalkingRun(
        states=states, zref_x=windows[0], zref_y=windows[1], theta=windows[2], d=d,
        solved=solved, active=n_active > 0, n_active=n_active, cost=cost, statuses=statuses,
        description=(
            f"gap_scenario (zmpwalk.sim.scenarios): 14 steps of 0.5 s turning {turn:g} rad, "
            f"pushes 9-14 N for 0.1 s every 0.4-0.6 s, model-level Cart-and-Table simulator; "
            f"{n} ticks, "
            f"{int(solved.sum())} with a QP, {int((n_active > 0).sum())} with active rows "
            f"(up to {int(n_active.max())})"
        ),
    )  # fmt: skip


def _check_against_controller(ctrl, d, theta_future, half, k) -> None:
    qp = ctrl.last_qp()
    phi = ctrl.Phi
    upper, lower = rectangle_bounds(d, theta_future, half)
    checks = {
        "f": (linear_term(phi, d), qp["f"]),
        "A": (rectangle_rows(phi, theta_future), qp["A"]),
        "upper": (upper, qp["upper"]),
        "lower": (lower, qp["lower"]),
    }
    for name, (mine, theirs) in checks.items():
        scale = max(1.0, float(np.max(np.abs(theirs))))
        if not np.allclose(mine, theirs, rtol=1e-9, atol=1e-12 * scale):
            raise RuntimeError(
                f"tick {k}: the benchmark's QP ({name}) differs from the controller's last_qp(); "
                "the prediction model and the controller disagree"
            )
