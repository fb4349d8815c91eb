"""The rotated support rectangles of the constrained Laguerre LMPC (eq. 29, Fig. 7).

At every predicted sample ``m`` the ZMP error is expressed in the support frame rotated by
``theta_m``: ``R(theta_m)^T e``. :class:`SupportRows` keeps ``cos``/``sin`` of the orientation
window ``theta(k+1..k+Np)`` and builds from them the two-sided rows
``[E B, F B; -F B, E B]`` (``E = diag(cos theta)``, ``F = diag(sin theta)``) for a basis ``B``
(``Phi`` for ``A_c``, ``Phi R_b^-1`` for the exact solver's variables).

The cosines and sines live in a mirrored ring: plan sample ``q`` at positions ``q`` and
``q + Np``, so the window starting at position ``p`` is the slice ``[p, p + Np)``. A window that
slid by one sample (the plan moving on by one tick) costs one ``cos``/``sin``; any other change
recomputes the window; an unchanged one costs nothing.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["SupportRows"]


class SupportRows:
    """Orientation window and rotated-rectangle rows for ``horizon`` samples.

    Args:
        bases: the ``(Np, n)`` matrices the rows are built on, by name (e.g. ``{"ac": Phi,
            "m": Phi R_b^-1}``).
    """

    def __init__(self, horizon: int, bases: dict[str, np.ndarray]):
        np_ = self.horizon = int(horizon)
        self.ring0 = np.empty((2, 2 * np_))  # [c; -s]: the first column of R^T
        self.ring1 = np.empty((2, 2 * np_))  # [s; c]: the second one
        self._views0 = [self.ring0[:, p : p + np_] for p in range(np_)]
        self._views1 = [self.ring1[:, p : p + np_] for p in range(np_)]
        self._coef = np.empty((2, np_, 2, 1))  # [i, m, j]: block (i, j) of R(theta_m)^T
        # each basis repeated per block, for rows = coef * basis (one product)
        self._blocks = {
            name: np.ascontiguousarray(
                np.broadcast_to(b[None, :, None, :], (2, np_, 2, b.shape[1]))
            )
            for name, b in bases.items()
        }
        self._tmp = np.empty((2, np_))
        self.position = 0  # ring position of the window's first sample
        self._same_run = 0  # trailing samples of the window equal to its last one
        self.constant_rotation = None  # R(theta)^T if theta is constant over the window
        self.key: bytes | None = None  # bytes of the cached window theta(k+1..k+Np)

    def set_orientation(self, theta_future: np.ndarray, key: bytes) -> None:
        """Cache ``cos``/``sin`` of ``theta(k+1..k+Np)`` (``key``: its bytes).

        If the window is the previous one slid by one sample, only the new last sample's
        ``cos``/``sin`` are computed (ring buffer). Raises ``ValueError`` on a non-finite angle.
        """
        old = self.key
        np_ = self.horizon
        r0, r1 = self.ring0, self.ring1
        if old is not None and key[:-8] == old[8:]:  # slid by one sample
            th = float(theta_future[-1])
            if not math.isfinite(th):
                raise ValueError("theta must be finite")
            c, sn = math.cos(th), math.sin(th)
            p = self.position  # the sample leaving the window: its slots take the new one
            q = p + np_
            r0[0, p] = r0[0, q] = r1[1, p] = r1[1, q] = c
            r1[0, p] = r1[0, q] = sn
            r0[1, p] = r0[1, q] = -sn
            self.position = p + 1 if p + 1 < np_ else 0
            self._same_run = self._same_run + 1 if key[-8:] == old[-8:] else 1
        else:
            if not math.isfinite(float(theta_future.sum())):
                raise ValueError("theta must be finite")
            np.cos(theta_future, out=r0[0, :np_])
            np.sin(theta_future, out=r1[0, :np_])
            r1[1, :np_] = r0[0, :np_]
            np.negative(r1[0, :np_], out=r0[1, :np_])
            self.position = 0
            differs = np.flatnonzero(theta_future != theta_future[-1])
            self._same_run = np_ - 1 - int(differs[-1]) if len(differs) else np_
        if self._same_run >= np_:  # one orientation over the whole window
            p = self.position
            self.constant_rotation = np.array([[r0[0, p], r1[0, p]], [r0[1, p], r1[1, p]]])
        else:
            self.constant_rotation = None
        self.key = key

    def build(self, basis: str, out: np.ndarray) -> None:
        """Rows ``[E B, F B; -F B, E B]`` (eq. 29) on the basis named ``basis`` into ``out``
        (2 Np x 2n)."""
        blocks = self._blocks[basis]
        coef, p = self._coef, self.position
        coef[:, :, 0, 0] = self._views0[p]
        coef[:, :, 1, 0] = self._views1[p]
        np.multiply(coef, blocks, out=out.reshape(blocks.shape))

    def rotate(self, e: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Errors ``e`` (2, Np) in the support frames: ``[c e_x + s e_y; c e_y - s e_x]``."""
        if self.constant_rotation is not None:  # one orientation over the whole window
            return np.dot(self.constant_rotation, e, out=out)
        p = self.position
        np.multiply(self._views0[p], e[0], out=out)  # [c; -s] e_x
        np.multiply(self._views1[p], e[1], out=self._tmp)  # [s; c] e_y
        np.add(out, self._tmp, out=out)
        return out
