"""Configuration of the controllers (paper sections III and IV)."""

from __future__ import annotations

from zmpwalk.settings import param, section


@section
class PreviewConfig:
    """Preview control with the inverse system (eqs. 4-10)."""

    horizon: int = param(100, ge=1, le=1000, doc="preview horizon Np [samples] (paper: 100)")
    qe: float = param(1.0, gt=0.0, doc="weight Qe on the ZMP error (eq. 4)")
    qx: float = param(0.0, ge=0.0, doc="weight Qx (times identity) on state increments (eq. 4)")
    r: float = param(1e-6, gt=0.0, doc="weight R on input increments (eq. 4)")
    inverse_poles: tuple[float, float, float] = param(
        (0.85, 0.87, 0.94),
        ge=0.0,
        lt=1.0,
        doc="closed-loop poles of the stabilised inverse system (eq. 10; the paper gives none, "
        "see zmpwalk.control.inverse_system)",
    )
    inverse_system: bool = param(True, doc="inject the inverse system's auxiliary ZMP (eqs. 6-10)")
    aux_zmp_gain: float = param(
        0.3,
        ge=0.0,
        le=2.0,
        doc="scale of the sensed ZMP error fed to the inverse system as its auxiliary ZMP",
    )


@section
class LMPCConfig:
    """Linear MPC on a Laguerre basis (eqs. 13-31); defaults and the stable range:
    docs/design/lmpc.md."""

    horizon: int = param(100, ge=1, le=1000, doc="prediction horizon Np [samples] (paper: 100)")
    n: int = param(15, ge=1, le=200, doc="number N of Laguerre functions per axis (paper: 15)")
    alpha: float = param(0.8, ge=0.0, lt=1.0, doc="Laguerre pole alpha (paper: 0.8)")
    r: float = param(
        1e-5,
        gt=0.0,
        doc="weight R_L (times identity) on the Laguerre coefficients; with Np=100, N=15, "
        "alpha=0.8 the nominal closed loop is unstable below ~4e-7 (docs/design/lmpc.md)",
    )
    solver: str = param(
        "exact", choices=("exact", "penalty"), doc="QP solver of the constrained LMPC"
    )
    foot_size: tuple[float, float] = param(
        (0.16, 0.09), gt=0.0, le=0.5, doc="ZMP error rectangle (sx, sy) [m] (NAO sole ~0.157x0.088)"
    )
    penalty_tol: float = param(
        1e-6, gt=0.0, le=1e-2, doc="penalty method: violation tolerance [m] (Algorithm 1)"
    )
    penalty_max_iter: int = param(
        1000,
        ge=1,
        le=1000000,
        doc="penalty method: iteration cap per QP (Algorithm 1); reaching it falls back to the "
        "relaxed rectangle solved by daqp (the walk of docs/design/lmpc.md needs at most ~740)",
    )
