"""Constrained linear MPC on a Laguerre basis, both axes in one QP (paper eqs. 28-31).

Per axis the prediction is ``Z = T x_e + Phi eta`` (eq. 25, see :mod:`zmpwalk.control.lmpc`).
Both axes share one QP in ``eta = [eta_x; eta_y]`` (2n variables):

    minimise  eta^T H eta + f^T eta,   H = blkdiag(Phi^T Phi + R_L, Phi^T Phi + R_L),
              f = [2 Phi^T (T x_e^x - Z_ref^x); 2 Phi^T (T x_e^y - Z_ref^y)]          (eq. 28)

subject to, at every predicted sample ``m = 1..Np``, the ZMP error from the reference lying in a
foot-sized rectangle (``sx`` long, ``sy`` wide) rotated by the support orientation ``theta_m``
(eq. 29, Fig. 7)::

    |  cos(theta_m) e_x(m) + sin(theta_m) e_y(m) | <= sx / 2
    | -sin(theta_m) e_x(m) + cos(theta_m) e_y(m) | <= sy / 2,   e = Z(k+m|k) - Z_ref(k+m)

i.e. ``lower <= A_c eta <= upper`` with ``2 Np`` two-sided rows (the paper's ``4 Np`` one-sided
rows ``[E Phi, F Phi; -F Phi, E Phi; -E Phi, -F Phi; F Phi, -E Phi]``, ``E = diag(cos theta)``,
``F = diag(sin theta)``). In single support ``theta`` is the support foot's yaw; in double support
the caller passes the orientation of the moving foot of Fig. 7, interpolated from the previous
support foot to the next; the rectangle is always centred on the reference ZMP. The applied input
is the first increment ``Delta u = [L(0)^T eta_x, L(0)^T eta_y]`` (eq. 31).

What is precomputed: ``Phi``, ``T``, ``H``, ``(Phi^T Phi + R_L)^-1 Phi^T`` (the unconstrained
optimum), the Cholesky factor ``2H = R^T R`` with ``Phi R_b^-1`` and the solver set-up for ``H``.
The constraint matrix depends only on the orientation window ``theta[1:]``: its cosines and sines
are cached in a ring buffer; a window that slid by one sample (the plan moving on by one tick)
costs one ``cos``/``sin``, any other change recomputes the window, an unchanged one nothing. The
rows are rebuilt from them only when a QP actually has to be solved. Each tick first checks the
unconstrained optimum against the rows; the solver runs only if a row is violated, and then
solves for the step ``delta = eta - eta_unc`` from it (no linear term; the bounds come from the
rotated error already computed for the check). The exact solver (daqp) works in
``z = R delta``, where its Hessian is the identity: ``min 1/2 z^T z`` s.t.
``lower <= A_c R^-1 z <= upper`` is the same QP (same rows, multipliers and optimum), and daqp
then needs no products with ``R^-1`` when the rows change (a turning walk changes them on most
QP ticks). Its ``daqp.Model`` is warm-started from the previous QP's working set (cold after
:meth:`ConstrainedLaguerreMPC.reset`).

Infeasible or failed QPs never pass silently. Strong pushes make the hard-constrained problem
infeasible (with a ZMP-only cost the QP stays feasible while the CoM starts to fall, and becomes
infeasible once the fall is too far along for the decaying Laguerre inputs to hold the ZMP); the
penalty method can hit its iteration cap. The fallback is:

1. ``"fallback_relaxed"``: the rectangle is grown by the smallest uniform margin ``s`` [m] that
   makes the QP feasible, found by a first QP in ``[s; eta]``: ``min w s^2 + eta^T H eta`` s.t.
   ``lower - s <= A_c eta <= upper + s``, ``s >= 0``, ``w = 1e8`` (solved in ``[s; z]``, where
   its Hessian is diagonal, ``diag(w, I/2)``: ~170 daqp iterations, <1 ms, on the hardest
   case of the benchmark, instead of ~600 iterations, ~5 ms, with the full ``H``; always
   feasible; ``s`` comes
   within ~0.1 % of the smallest margin, checked against an LP in the tests). The controller then
   applies the exact optimum of the original cost within the rectangle grown by ``s`` (slightly
   enlarged, ``relaxation_margin``, so that the first QP's point is strictly feasible): the
   predicted ZMP leaves the rectangle by at most ``s``, as little as the dynamics allow. Both QPs
   are solved with daqp, whatever the main solver. This is the best the ZMP can do; it does not
   make an uncapturable push capturable (that needs a step adjustment, eqs. 35-36).
2. ``"fallback_unconstrained"``: if even that fails, the unconstrained optimum (eq. 26).

Each tick's outcome is in :attr:`ConstrainedLaguerreMPC.last_solution` (:class:`LMPCSolution`)
and the counts in :attr:`ConstrainedLaguerreMPC.stats` (:class:`LMPCStats`).
"""

from __future__ import annotations

import math
import numbers

import numpy as np

from zmpwalk.control.lmpc import (
    DEFAULT_R,
    LaguerreMPC,
    validate_model,
    validate_weight,
    validate_window,
)
from zmpwalk.control.lmpc_result import LMPCSolution, LMPCStats
from zmpwalk.control.qp import SOLVERS, DaqpSolver, QPResult, make_solver
from zmpwalk.control.support_rows import SupportRows

__all__ = ["ConstrainedLaguerreMPC", "LMPCSolution", "LMPCStats"]

_NO_ROWS = np.zeros(0, dtype=np.intp)
_NO_ROWS.setflags(write=False)


def _validate_foot_size(foot_size) -> tuple[float, float]:
    try:
        sx, sy = foot_size
        ok = all(
            isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v) and v > 0
            for v in (sx, sy)
        )
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise ValueError(
            f"foot_size must be two finite lengths (sx, sy) > 0 [m], got {foot_size!r}"
        )
    return float(sx), float(sy)


class ConstrainedLaguerreMPC:
    """Constrained Laguerre LMPC of both axes (eqs. 28-31).

    Parameters
    ----------
    model : CartTable
    horizon, n, alpha, r : as :class:`zmpwalk.control.LaguerreMPC` (``r`` is ``R_L = r I``).
    foot_size : (sx, sy) [m], the rectangle in the support frame (x along the foot).
    solver : ``"exact"`` (daqp, default), ``"penalty"`` (the paper's Algorithm 1) or
        ``"quadprog"``.
    solver_options : passed to the solver (penalty: ``tol``, ``max_iter``; exact: daqp settings).
    slack_weight : weight ``w`` of the squared margin in the fallback's first QP.

    ``step(x_x, x_y, zref_x, zref_y, theta)`` takes the 3-states of both axes at sample ``k``,
    the reference windows (length ``horizon + 1``, index 0 the current sample) and the support
    orientation window ``theta`` (yaw about the vertical [rad], length ``horizon + 1``, index ``m``
    for sample ``k + m``; index 0 is not used) and returns the jerks ``(u_x, u_y)``.
    """

    def __init__(
        self,
        model,
        horizon: int = 100,
        n: int = 15,
        alpha: float = 0.8,
        r: float = DEFAULT_R,
        foot_size: tuple[float, float] = (0.16, 0.09),
        solver: str = "exact",
        solver_options: dict | None = None,
        slack_weight: float = 1e8,
    ):
        validate_model(model)
        if solver not in SOLVERS:
            raise ValueError(f"solver must be one of {', '.join(SOLVERS)}, got {solver!r}")
        self.model = model
        # one axis's unconstrained design (eqs. 17-27; validates horizon, n, alpha, r and
        # rejects an unstable nominal loop); both axes share it
        axis = LaguerreMPC(model, horizon, n, alpha, r)
        self.horizon, self.basis, self.n, self.alpha, self.r = (
            axis.horizon, axis.basis, axis.n, axis.alpha, axis.r
        )
        self.foot_size = _validate_foot_size(foot_size)
        self.solver_name = solver
        self.slack_weight = validate_weight(slack_weight, "slack_weight")

        nb = self.n
        self.Ae, self.be, self.ce = axis.Ae, axis.be, axis.ce
        self.T, self.Phi = axis.T, axis.Phi
        self.H = np.zeros((2 * nb, 2 * nb))
        self.H[:nb, :nb] = axis.H
        self.H[nb:, nb:] = axis.H
        self.gain = axis.gain
        self.spectral_radius = axis.spectral_radius
        self._setup_prediction_maps(model)
        self._setup_solvers(axis, solver, solver_options)
        self._setup_buffers()

    def _setup_prediction_maps(self, model) -> None:
        """The per-axis maps from the states to the predicted error (eqs. 17, 25, 26)."""
        # Precomputed maps, per axis (rows of (2, .) arrays):
        #   d   = T x_e - Z_ref = [x(k), x(k-1)] @ map_d - Z_ref   (eqs. 17, 25), with
        #         x_e = [x(k) - x(k-1); c^T x(k)]
        #   eta = K (Z_ref - T x_e) = d @ (-K^T)                  (unconstrained optimum, eq. 26)
        #   e   = d + Phi eta                                     (its predicted ZMP error)
        t_dx, t_z = self.T[:, :3], self.T[:, 3]
        map_now, map_prev = (t_dx + np.outer(t_z, model.c)).T, -t_dx.T
        # the two states live in alternating halves of a (2, 6) buffer (no copy per tick):
        # slot 0 holds x(k) on even ticks, slot 1 on odd ones; the map follows the slot
        self._maps_d = (
            np.ascontiguousarray(np.vstack([map_now, map_prev])),  # x(k) in columns 0..2
            np.ascontiguousarray(np.vstack([map_prev, map_now])),  # x(k) in columns 3..5
        )  # (6, Np) each
        self._map_d = self._maps_d[0]
        self._neg_gain_t = np.ascontiguousarray(-self.gain.T)  # (Np, n)
        self._phi_t = np.ascontiguousarray(self.Phi.T)  # (n, Np)
        self._phi2 = 2.0 * self.Phi  # f_axis = 2 Phi^T d_axis = d_axis @ (2 Phi)
        self._l0 = np.array(self.basis.L0)
        self._c = np.asarray(model.c, float)
        self._a_inv = np.linalg.inv(np.asarray(model.A, float))

    def _setup_solvers(self, axis: LaguerreMPC, solver: str, solver_options: dict | None) -> None:
        """The main QP solver, the exact solver in whitened variables and the fallback's."""
        np_, nb = self.horizon, self.n
        # daqp works on eta = R^-1 z with 2H = R^T R (R = blkdiag(R_b, R_b), upper triangular):
        # min 1/2 z^T z + (R^-T f)^T z s.t. lower <= M z <= upper, M = A_c R^-1. Its Hessian is
        # then the identity (daqp skips the factorisation and the products with R^-1 when the
        # rows change), and M is built like A_c from Phi R_b^-1. Same QP, same multipliers and
        # objective value (eq. 28).
        r_b = np.linalg.cholesky(2.0 * axis.H).T
        self._r_b_inv = np.linalg.inv(r_b)  # upper triangular
        self._r_b_inv_t = np.ascontiguousarray(self._r_b_inv.T)
        self._r_b_t = np.ascontiguousarray(r_b.T)
        self._phi_r = np.ascontiguousarray(self.Phi @ self._r_b_inv)  # (Np, n)
        self._phi_r2 = 2.0 * self._phi_r  # f_z = R^-T f: per axis d_axis @ (2 Phi R_b^-1)
        self.solver = make_solver(solver, **(solver_options or {}))
        # fallback (module docstring): exact solver for the relaxed QP, and the margin QP
        if solver == "exact":
            self._exact = self.solver
        else:
            self.solver.setup(self.H, None)
            self._exact = DaqpSolver()
        self._exact.setup(0.5 * np.eye(2 * nb), None)  # z-space: daqp gets 2 (I / 2) = I
        # the fallback's margin QP in [s; z]: min w s^2 + 1/2 z^T z (public: tests inject faults)
        self.margin_solver = DaqpSolver()
        h1 = np.zeros((2 * nb + 1, 2 * nb + 1))
        h1[0, 0] = self.slack_weight
        h1[1:, 1:] = 0.5 * np.eye(2 * nb)
        self.margin_solver.setup(h1, None)
        self._margin_rows_build = -1  # build of M the margin rows belong to
        self._f1 = np.zeros(2 * nb + 1)
        self._relax_upper = np.empty(2 * np_)
        self._relax_lower = np.empty(2 * np_)
        self.relaxation_margin = (1e-3, 1e-6)  # s -> s (1 + rel) + abs
        self._tol = self.solver.feasibility_tol

    def _setup_buffers(self) -> None:
        """The support rectangles, the constraint rows and the per-tick work arrays."""
        np_, nb = self.horizon, self.n
        sx, sy = self.foot_size
        self._half2 = np.array([[sx / 2] * np_, [sy / 2] * np_])  # (2, Np)
        self._half = self._half2.reshape(-1)
        self._ac_stale = True  # A_c not yet built for the cached window
        self._m_stale = True  # M = A_c R^-1 not yet built for the cached window
        self._window_built = False  # one of them built for this window (constraint_builds)
        self._m_builds = 0  # builds of M (the margin rows follow them)
        self.A_c = np.zeros((2 * np_, 2 * nb))
        self._m_rows = np.zeros((2 * np_, 2 * nb))  # M = A_c R^-1
        self._rows = SupportRows(np_, {"ac": self.Phi, "m": self._phi_r})
        # per-tick buffers
        self._window_shape = (np_ + 1,)
        self._xx = np.zeros((2, 6))  # x(k) and x(k-1) per axis, in the halves given by _slot
        self._halves = (self._xx[:, :3], self._xx[:, 3:])
        self._slot = 0  # the half x(k) is written to this tick
        self._x_tmp = np.empty((2, 3))
        self._zref = np.empty((2, np_))
        self._zref0 = self._zref[0]
        self._zref1 = self._zref[1]
        self._d = np.empty((2, np_))
        self._d_flat = self._d.reshape(-1)
        self._err = np.empty((2, np_))
        self._err_flat = self._err.reshape(-1)
        self._rot = np.empty((2, np_))
        self._rot_flat = self._rot.reshape(-1)
        self._excess = np.empty((2, np_))
        self._excess_flat = self._excess.reshape(-1)
        self._zeros = np.zeros(2 * nb)
        self._off = np.empty((2, np_))
        self._upper = np.empty(2 * np_)
        self._lower = np.empty(2 * np_)
        self._f2 = np.empty((2, nb))
        self._f = self._f2.reshape(-1)
        self._fz2 = np.empty((2, nb))
        self._fz = self._fz2.reshape(-1)
        self._eta_qp2 = np.empty((2, nb))
        self._eta_qp = self._eta_qp2.reshape(-1)
        self._neg_half = -self._half
        self._eta2 = np.empty((2, nb))
        self._eta_unc = self._eta2.reshape(-1)
        self._du = np.empty(2)
        self._u_prev = np.zeros(2)
        self._started = False
        self.eta = np.zeros(2 * nb)
        self._eta_view = self.eta.reshape(2, nb)
        self.stats = LMPCStats()
        self.last_solution: LMPCSolution | None = None

    @classmethod
    def from_config(cls, model, cfg) -> ConstrainedLaguerreMPC:
        """Build from a :class:`zmpwalk.control.config.LMPCConfig`."""
        options = (
            {"tol": cfg.penalty_tol, "max_iter": cfg.penalty_max_iter}
            if cfg.solver == "penalty"
            else {}
        )
        return cls(
            model, horizon=cfg.horizon, n=cfg.n, alpha=cfg.alpha, r=cfg.r,
            foot_size=tuple(cfg.foot_size), solver=cfg.solver, solver_options=options,
        )  # fmt: skip

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        """Forget the previous states and inputs (next ``step`` starts from ``u(k-1) = 0``)."""
        self._xx[:] = 0.0
        self._slot = 0
        self._u_prev[:] = 0.0
        self._started = False
        self.last_solution = None
        for solver in (self.solver, self._exact, self.margin_solver):
            if hasattr(solver, "cold_start"):  # a reset controller repeats a fresh one exactly
                solver.cold_start()

    def reset_stats(self) -> None:
        self.stats = LMPCStats()

    @property
    def u_prev(self) -> np.ndarray:
        return self._u_prev.copy()

    # ------------------------------------------------------------ constraints
    def _set_orientation(self, theta_future: np.ndarray, key: bytes) -> None:
        """New orientation window ``theta(k+1..k+Np)``: the rows are rebuilt lazily."""
        self._rows.set_orientation(theta_future, key)
        self._ac_stale = self._m_stale = True
        self._window_built = False
        self.stats.orientation_updates += 1

    def _rotate(self, e: np.ndarray, out: np.ndarray) -> np.ndarray:
        return self._rows.rotate(e, out)

    def _count_build(self) -> None:
        if not self._window_built:
            self._window_built = True
            self.stats.constraint_builds += 1

    def _need_ac(self) -> None:
        """Rows of eq. 29, two-sided: ``A_c = [E Phi, F Phi; -F Phi, E Phi]`` (eq. 29)."""
        if self._ac_stale:
            self._rows.build("ac", self.A_c)
            if self.solver is not self._exact:
                self.solver.setup(None, self.A_c)
            self._ac_stale = False
            self._count_build()

    def _need_m(self) -> None:
        """The rows of eq. 29 in daqp's variables: ``M = A_c R^-1`` (from ``Phi R_b^-1``)."""
        if self._m_stale:
            self._rows.build("m", self._m_rows)
            self._exact.setup(None, self._m_rows)
            self._m_stale = False
            self._m_builds += 1
            self._count_build()

    def constraint_rows(self, theta: np.ndarray) -> np.ndarray:
        """``A_c`` (2 Np x 2n) for an orientation window (length horizon + 1), for inspection."""
        theta = self._check_window(theta, "theta")
        key = theta[1:].tobytes()
        if key != self._rows.key:
            self._set_orientation(theta[1:], key)
        self._need_ac()
        return self.A_c.copy()

    # ------------------------------------------------------------------- step
    def step(
        self,
        x_x: np.ndarray,
        x_y: np.ndarray,
        zref_x: np.ndarray,
        zref_y: np.ndarray,
        theta: np.ndarray,
    ) -> tuple[float, float]:
        """Jerks ``(u_x, u_y)`` of the receding-horizon law (eq. 31) for this tick."""
        zref_x = np.asarray(zref_x, dtype=float)
        zref_y = np.asarray(zref_y, dtype=float)
        theta = np.asarray(theta, dtype=float)
        shape = self._window_shape
        if zref_x.shape != shape or zref_y.shape != shape or theta.shape != shape:
            for name, arr in (("zref_x", zref_x), ("zref_y", zref_y), ("theta", theta)):
                self._check_window_shape(arr, name)
        xx = self._xx  # x(k) and x(k-1) per axis, x(k) in half `slot`
        slot = self._slot
        try:
            xx[0, 3 * slot : 3 * slot + 3] = x_x
            xx[1, 3 * slot : 3 * slot + 3] = x_y
        except (ValueError, TypeError):
            for name, arr in (("x_x", x_x), ("x_y", x_y)):
                if np.shape(arr) != (3,):
                    raise ValueError(
                        f"{name} must be the 3-state [c, c_dot, c_ddot], got shape {np.shape(arr)}"
                    ) from None
            raise
        if not self._started:  # previous state consistent with u(k-1) = 0
            np.dot(self._halves[slot], self._a_inv.T, out=self._x_tmp)
            self._halves[1 - slot][:] = self._x_tmp
        key = theta[1:].tobytes()
        if key != self._rows.key:
            self._set_orientation(theta[1:], key)

        d = self._d  # T x_e - Z_ref per axis (eqs. 17, 25)
        np.dot(xx, self._maps_d[slot], out=d)
        self._zref0[:] = zref_x[1:]
        self._zref1[:] = zref_y[1:]
        np.subtract(d, self._zref, out=d)
        eta2 = self._eta2  # unconstrained optimum eta = -K d (eq. 26)
        np.dot(d, self._neg_gain_t, out=eta2)
        err = self._err  # its predicted ZMP error d + Phi eta
        np.dot(eta2, self._phi_t, out=err)
        np.add(err, d, out=err)
        rot = self._rotate(err, self._rot)  # R^T e = A_c eta_unc + off (kept for the bounds)
        excess = self._excess
        np.abs(rot, out=excess)
        np.subtract(excess, self._half2, out=excess)
        flat = self._excess_flat
        viol = float(flat[flat.argmax()])  # argmax: NaN wins, like max
        if not (math.isfinite(viol) and math.isfinite(zref_x[0] + zref_y[0])):
            self._diagnose(x_x, x_y, zref_x, zref_y, theta)
        d_flat = self._d_flat
        const = float(d_flat.dot(d_flat))
        eta = self._eta_unc
        e_flat = self._err_flat
        cost = float(e_flat.dot(e_flat)) + self.r * float(eta.dot(eta))

        stats = self.stats
        stats.ticks += 1
        if viol <= self._tol:
            sol = LMPCSolution(
                "unconstrained", None, 0, _NO_ROWS, max(viol, 0.0), cost - const, cost, False
            )
            stats.unconstrained += 1
        else:
            sol, eta = self._solve(const, cost)
            stats.statuses[sol.status] = stats.statuses.get(sol.status, 0) + 1
            if sol.n_active:
                stats.active_ticks += 1
                stats.max_active = max(stats.max_active, sol.n_active)
            stats.max_violation = max(stats.max_violation, sol.max_violation)

        self.eta[:] = eta
        du = self._du
        np.dot(self._eta_view, self._l0, out=du)  # eq. 31
        u = self._u_prev
        np.add(u, du, out=u)
        self._slot = 1 - slot  # x(k) becomes x(k-1) where it is
        self._started = True
        self.last_solution = sol
        return float(u[0]), float(u[1])

    def _solve(self, const: float, cost_unc: float) -> tuple[LMPCSolution, np.ndarray]:
        """QP of eqs. 28-29 for this tick (the unconstrained optimum violates some row).

        Solved for the step from the unconstrained optimum, ``eta = eta_unc + delta``: the cost
        is then ``delta^T H delta + cost_unc`` (no linear term) and the rows are
        ``-half - R^T e_unc <= A_c delta <= half - R^T e_unc`` with ``R^T e_unc`` already at hand
        from the check. The exact solver works on ``z = R delta`` (see ``__init__``).
        """
        stats = self.stats
        stats.qp_solves += 1
        exact = self.solver is self._exact
        rot = self._rot_flat  # A_c eta_unc + off
        upper, lower = self._upper, self._lower
        np.subtract(self._half, rot, out=upper)
        np.subtract(self._neg_half, rot, out=lower)
        if exact:
            self._need_m()
        else:
            self._need_ac()
        res: QPResult = self.solver.solve(self._zeros, upper, lower)
        stats.max_iterations = max(stats.max_iterations, res.iterations)
        if res.ok:
            eta = self._eta_from_step(res.x, in_z=exact)
            cost = res.objective + cost_unc
            sol = LMPCSolution(
                res.status, res.status, res.iterations, res.active, res.max_violation,
                cost - const, cost, False,
            )  # fmt: skip
            return sol, eta
        if res.status == "infeasible":
            stats.infeasible += 1
        elif res.status == "iteration_limit":
            stats.iteration_limit += 1
        else:
            stats.failed += 1
        stats.fallbacks += 1
        if not exact:
            self._need_m()
        relaxed, margin, extra_iters = self._relaxed_solve(upper, lower)
        if relaxed is not None:
            stats.fallback_relaxed += 1
            eta = self._eta_from_step(relaxed.x, in_z=True)
            status = "fallback_relaxed"
            active = relaxed.active
        else:
            stats.fallback_unconstrained += 1
            eta = self._eta_unc
            status = "fallback_unconstrained"
            active = _NO_ROWS
            margin = 0.0
        # the applied eta's predicted error, its excursion and cost (eqs. 24-25, 29)
        e2 = np.dot(eta.reshape(2, -1), self._phi_t)
        e2 += self._d
        cost = float(e2.reshape(-1).dot(e2.reshape(-1))) + self.r * float(eta.dot(eta))
        rot2 = self._rotate(e2, np.empty_like(e2))
        viol = float(np.max(np.abs(rot2) - self._half2))
        sol = LMPCSolution(
            status, res.status, res.iterations + extra_iters, active, max(viol, 0.0),
            cost - const, cost, True, margin,
        )  # fmt: skip
        return sol, eta

    def _eta_from_step(self, step: np.ndarray, in_z: bool) -> np.ndarray:
        """``eta = eta_unc + delta`` with ``delta = R^-1 z`` (``in_z``) or ``delta = step``."""
        out = self._eta_qp
        if in_z:
            np.dot(step.reshape(2, -1), self._r_b_inv_t, out=self._eta_qp2)
            np.add(out, self._eta_unc, out=out)
        else:
            np.add(step, self._eta_unc, out=out)
        return out

    def _relaxed_solve(self, upper, lower) -> tuple[QPResult | None, float, int]:
        """Fallback 1: smallest uniform margin ``s``, then the exact optimum within it.

        Both in ``z = R delta`` (see :meth:`_solve`). The margin QP's ``eta^T H eta`` is
        ``1/2 |z + z_unc|^2``, ``z_unc = R eta_unc``: linear term ``[0; z_unc]``.
        """
        np_, nb = self.horizon, self.n
        m = 2 * np_
        if self._margin_rows_build != self._m_builds:
            # rows [-1, M] y <= upper (lower -inf) and [1, M] y >= lower (upper +inf)
            a1 = np.zeros((2 * m, 2 * nb + 1))
            a1[:m, 0] = -1.0
            a1[m:, 0] = 1.0
            a1[:m, 1:] = self._m_rows
            a1[m:, 1:] = self._m_rows
            self.margin_solver.setup(None, a1)
            self._margin_rows_build = self._m_builds
            self._u1 = np.empty(2 * m + 1)  # first element: simple bound on s
            self._l1 = np.empty(2 * m + 1)
        u1, l1 = self._u1, self._l1
        u1[0], l1[0] = 1e30, 0.0
        u1[1 : m + 1] = upper
        l1[1 : m + 1] = -1e30
        u1[m + 1 :] = 1e30
        l1[m + 1 :] = lower
        np.dot(self._eta2, self._r_b_t, out=self._f1[1:].reshape(2, nb))  # z_unc
        first = self.margin_solver.solve_bounded(self._f1, u1, l1)
        iters = first.iterations
        if not first.ok or not np.all(np.isfinite(first.x)):
            return None, 0.0, iters
        rel, absolute = self.relaxation_margin
        margin = max(float(first.x[0]), 0.0) * (1.0 + rel) + absolute
        np.add(upper, margin, out=self._relax_upper)
        np.subtract(lower, margin, out=self._relax_lower)
        second = self._exact.solve(self._zeros, self._relax_upper, self._relax_lower)
        iters += second.iterations
        if not second.ok or not np.all(np.isfinite(second.x)):
            return None, 0.0, iters
        return second, margin, iters

    # ------------------------------------------------------------- inspection
    def predicted_zmp(self) -> np.ndarray:
        """Predicted ZMP ``Z = T x_e + Phi eta`` (Np, 2) of the last tick (eq. 25)."""
        return (self._d + self._zref + self._eta_view @ self._phi_t).T

    def last_qp(self) -> dict:
        """The last tick's QP (eqs. 28-29) as copies: ``H, f, A, upper, lower`` and ``constant``.

        ``lower <= A eta <= upper``; ``eta^T H eta + f^T eta + constant`` is the horizon cost.
        Available whether or not the tick needed a solver (for studies and tests).
        """
        self._need_ac()
        f = (self._d @ self._phi2).reshape(-1)
        off = self._rotate(self._d, np.empty_like(self._d)).reshape(-1)
        flat_d = self._d.reshape(-1)
        return {
            "H": self.H.copy(),
            "f": f,
            "A": self.A_c.copy(),
            "upper": self._half - off,
            "lower": -self._half - off,
            "constant": float(flat_d @ flat_d),
        }

    def _check_window_shape(self, arr: np.ndarray, name: str) -> None:
        if arr.shape != self._window_shape:
            raise ValueError(
                f"{name} must be a window of horizon + 1 = {self.horizon + 1} samples, "
                f"got shape {arr.shape}"
            )

    def _check_window(self, arr, name: str) -> np.ndarray:
        return validate_window(arr, self.horizon, name)

    def _diagnose(self, x_x, x_y, zref_x, zref_y, theta) -> None:
        self._rows.key = None  # do not keep a non-finite orientation window cached
        pairs = (("x_x", x_x), ("x_y", x_y), ("zref_x", zref_x), ("zref_y", zref_y))
        for name, arr in (*pairs, ("theta", theta)):
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"{name} must be finite, got non-finite values")
        raise ValueError("non-finite prediction (state too large?)")

    def __repr__(self) -> str:
        return (
            f"ConstrainedLaguerreMPC(horizon={self.horizon}, n={self.n}, alpha={self.alpha}, "
            f"r={self.r:g}, foot_size={self.foot_size}, solver={self.solver_name!r})"
        )
