"""Element tangents by finite differences of the element-gradient kernel on perturbed copies of the
elements: the small models' tangent (issue 17).

The element Hessians K_e = d2U_e/dq_e^2 of the plate elements and of the bonded junctions are finite
differences of their element gradients. Their tangent kernels (``thin_plate.tangent_columns``,
``junction.junction_tangent_kernel``) take the differences column by column inside one launch, which is
the fast way for many elements; but a kernel's first call in a process (Taichi's front end and the code
generation from the cached bitcode) costs 0.1-0.2 s, more than all the tangents of a small run. Below a
few tens of elements the gradient kernel, loaded anyway for the force, evaluates them instead, in one
launch on a batch of ``n_copies`` disconnected copies of every element, copy c with at most one coordinate
moved::

    forward:  copy 0 at q_e,            copy 1 + j at q_e + h_j e_j     (1 + m copies)
    central:  copy j at q_e + h_j e_j,  copy m + j at q_e - h_j e_j     (2 m copies)

    K_e[:, j] = (g_e(copy 1 + j) - g_e(copy 0)) / h_j            (forward)
              = (g_e(copy j) - g_e(copy m + j)) / (h+_j + h-_j)    (central)

with h_j the step actually taken, ``(q_j + h) - q_j`` in floating point (exact), so that the rounding of
``q_j + h`` does not enter the quotient. The batch's constant per-element data are the elements' own,
repeated ``n_copies`` times (:meth:`PerturbedCopies.repeat`): memory ``n_copies`` times the elements',
which is why only small models take this path.
"""
from __future__ import annotations

import numpy as np

SCHEMES = ("forward", "central")


class PerturbedCopies:
    """The perturbed element coordinates of a batch and the difference quotients of its gradients.

    Parameters
    ----------
    index : (n_elem, m) int
        Full-coordinate index of each element coordinate, in the order of the element gradient.
    scale : (n_elem, m) float
        Step of each coordinate per unit relative step: h = rel * scale (the element size for a position,
        1 for a gradient coordinate, as the tangent kernels take it).
    scheme : "forward" or "central"
    dtype : numpy float type of the gradient kernel's coordinates (the steps are taken in it)
    """

    def __init__(self, index, scale, scheme: str, dtype=np.float64):
        if scheme not in SCHEMES:
            raise ValueError(f"scheme = {scheme!r} is not one of {SCHEMES}")
        self.index = np.asarray(index, dtype=np.intp)
        self.scale = np.asarray(scale, dtype=np.float64)
        if self.index.ndim != 2 or self.scale.shape != self.index.shape:
            raise ValueError(f"index {self.index.shape} and scale {self.scale.shape} must be the same (n_elem, m)")
        self.n_elem, self.m = self.index.shape
        self.central = scheme == "central"
        self.dtype = np.dtype(dtype)
        self.n_copies = 2 * self.m if self.central else 1 + self.m
        self._step = None

    @property
    def n_batch(self) -> int:
        """Elements of the batch: n_elem * n_copies, copy c of element e at e * n_copies + c."""
        return self.n_elem * self.n_copies

    def repeat(self, per_element) -> np.ndarray:
        """Per-element data (n_elem, ...) as the batch's (n_batch, ...), C-contiguous."""
        return np.ascontiguousarray(np.repeat(np.asarray(per_element), self.n_copies, axis=0))

    def coordinates(self, q_full, rel: float) -> np.ndarray:
        """(n_elem, n_copies, m) coordinates of the batch at the full coordinates ``q_full`` with the
        relative step ``rel``; keeps the steps taken for :meth:`hessians`."""
        qe = np.asarray(q_full)[self.index].astype(self.dtype)
        qb = np.repeat(qe[:, None, :], self.n_copies, axis=1)
        h = (rel * self.scale).astype(self.dtype)
        j = np.arange(self.m)
        if self.central:
            qb[:, j, j] += h
            qb[:, self.m + j, j] -= h
            step = qb[:, j, j] - qb[:, self.m + j, j]
        else:
            qb[:, 1 + j, j] += h
            step = qb[:, 1 + j, j] - qe
        self._step = step.astype(np.float64)
        if np.any(self._step == 0.0):
            raise ValueError(f"relative step {rel:g} vanishes against the coordinates (|q| up to "
                             f"{np.abs(qe).max():.3g}); take a larger one")
        return qb

    def hessians(self, gradients) -> np.ndarray:
        """(n_elem, m, m) K_e[e, i, j] from the batch's element gradients (n_batch, m) at the coordinates
        of the last :meth:`coordinates`."""
        g = np.asarray(gradients, dtype=np.float64).reshape(self.n_elem, self.n_copies, self.m)
        if self.central:
            d = g[:, : self.m, :] - g[:, self.m:, :]
        else:
            d = g[:, 1:, :] - g[:, :1, :]
        return np.ascontiguousarray(np.swapaxes(d / self._step[:, :, None], 1, 2))
