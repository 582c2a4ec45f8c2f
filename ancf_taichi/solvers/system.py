"""The narrow contract between the solvers and a mechanical system, and small systems to test them on.

The solvers never see a mesh, an element or Taichi. A system is anything with (free coordinates, n):

=====================  ======================================================================
``n``                  number of free coordinates
``q0``                 (n,) reference coordinates (zero elastic force there)
``mass()``             (n, n) constant, symmetric positive definite sparse mass matrix M
``elastic_force(q)``   (n,) Q_k = -dU/dq, the restoring elastic force
``external_force(q, t)``  (n,) Q_e (gravity, aerodynamics, point loads); may depend on q and t
``stiffness(q)``       (n, n) symmetric sparse tangent K = -dQ_k/dq (expensive: finite differences)
``strain_energy(q)``   U(q)
=====================  ======================================================================

Optionally ``set_time(t)``: a system whose constraints move with time (a prescribed hub rotation,
ancf_taichi/rotor.py) is told the time before the solvers evaluate its forces, tangent or strain energy
at that time; ``elastic_force``, ``stiffness`` and ``strain_energy`` then refer to it.

Optionally ``mass_factor()`` returning an object with ``solve(b)`` (e.g. a precomputed
:class:`~ancf_taichi.solvers.linalg.SPDFactor` of M); the solvers use it instead of factorising M
again.

The equations of motion (paper Sec. 5, Eqs 26-27) with optional Rayleigh damping are::

    M a = Q_k(q) + Q_e(q, t) - C v,        C = a_R M + b_R K(q0)

and static equilibrium is ``Q_k(q) + lam Q_e(q) = 0``.
"""
from __future__ import annotations

from typing import Callable, Protocol, runtime_checkable

import numpy as np
import scipy.sparse as sp

from ..errors import InputError


@runtime_checkable
class MechanicalSystem(Protocol):
    """What the static, modal, HHT and explicit solvers need from a model (see the module docstring)."""

    n: int
    q0: np.ndarray

    def mass(self) -> sp.csr_matrix: ...

    def elastic_force(self, q: np.ndarray) -> np.ndarray: ...

    def external_force(self, q: np.ndarray, t: float) -> np.ndarray: ...

    def stiffness(self, q: np.ndarray) -> sp.csr_matrix: ...

    def strain_energy(self, q: np.ndarray) -> float: ...


def check_system(system) -> None:
    """Raise :class:`InputError` when ``system`` lacks a member of the contract or has inconsistent sizes."""
    missing = [
        name
        for name in ("n", "q0", "mass", "elastic_force", "external_force", "stiffness", "strain_energy")
        if not hasattr(system, name)
    ]
    if missing:
        raise InputError(f"the system {type(system).__name__} lacks {missing} of the solver contract")
    q0 = np.asarray(system.q0)
    if q0.shape != (int(system.n),):
        raise InputError(f"system.q0 has shape {q0.shape}, expected ({int(system.n)},)")


def finite_difference_stiffness(
    force: Callable[[np.ndarray], np.ndarray], q: np.ndarray, *, eps: float = 1e-7
) -> sp.csr_matrix:
    """Central-difference tangent ``K = -d force / dq`` (symmetrised), column by column.

    Relative step ``eps * max(1, |q_j|)``. For the small test systems only: cost is 2 n force calls.
    """
    q = np.asarray(q, dtype=float)
    n = q.size
    K = np.empty((n, n))
    for j in range(n):
        dj = eps * max(1.0, abs(q[j]))
        qp = q.copy()
        qm = q.copy()
        qp[j] += dj
        qm[j] -= dj
        K[:, j] = -(np.asarray(force(qp)) - np.asarray(force(qm))) / (2.0 * dj)
    K = 0.5 * (K + K.T)
    return sp.csr_matrix(K)


#: random sign patterns tried by :func:`force_rounding` (the largest change is kept)
ROUNDING_SAMPLES = 2


def force_rounding(system, q: np.ndarray, *, samples: int = ROUNDING_SAMPLES, seed: int = 0,
                   f0: np.ndarray | None = None) -> float:
    """Rounding level of the elastic force at ``q`` (N): the largest change of ``Q_k`` when every
    coordinate moves by one unit in the last place (``np.spacing``), with random signs.

    Double precision cannot resolve a residual much below this: the coordinates of the nearest
    representable states differ by about one ulp, and the force of a stiff element is the difference of
    large terms (K |q| against K |u|: a blade tip 100 m from the root, stored to 1.4e-14 m, in an element
    of membrane stiffness 1e14 N/m changes its force by about 1 N per ulp). Where it exceeds the
    solvers' relative tolerance times the load, equilibrium is "converged" at this level instead (solvers/
    static.py). Costs ``samples`` force calls, and one more unless ``f0`` (the elastic force at ``q``) is
    given.
    """
    q = np.asarray(q, dtype=float)
    f0 = np.asarray(system.elastic_force(q) if f0 is None else f0, dtype=float)
    rng = np.random.default_rng(seed)
    ulp = np.spacing(np.abs(q))
    level = 0.0
    for _ in range(max(1, int(samples))):
        signs = rng.choice((-1.0, 1.0), size=q.size)
        df = np.asarray(system.elastic_force(q + signs * ulp), dtype=float) - f0
        level = max(level, float(np.linalg.norm(df)))
    return level


def rayleigh_damping(system, a_mass: float, b_stiffness: float):
    """``C = a_R M + b_R K(q0)`` as a sparse matrix, or ``None`` when both coefficients are zero."""
    a_mass = float(a_mass)
    b_stiffness = float(b_stiffness)
    if a_mass < 0.0 or b_stiffness < 0.0:
        raise InputError(
            f"rayleigh = ({a_mass:g}, {b_stiffness:g}): the coefficients must not be negative"
        )
    if a_mass == 0.0 and b_stiffness == 0.0:
        return None
    C = sp.csr_matrix((system.n, system.n))
    if a_mass:
        C = C + a_mass * sp.csr_matrix(system.mass())
    if b_stiffness:
        C = C + b_stiffness * sp.csr_matrix(system.stiffness(np.asarray(system.q0, dtype=float)))
    return sp.csr_matrix(C)


# --------------------------------------------------------------------------------------------------
# Systems with known answers (used by the tests; handy for trying a solver setting quickly)
# --------------------------------------------------------------------------------------------------


class LinearSystem:
    """``M a = -K (q - q0) + f(t)``: a linear system with constant matrices.

    ``f`` is an (n,) vector (a constant load) or a callable ``f(t) -> (n,)``.
    """

    def __init__(self, M, K, f=None, q0=None):
        self.M = sp.csr_matrix(M, dtype=float)
        self.K = sp.csr_matrix(K, dtype=float)
        n = self.M.shape[0]
        if self.M.shape != (n, n) or self.K.shape != (n, n):
            raise InputError(f"M {self.M.shape} and K {self.K.shape} must be square and of the same size")
        self.n = n
        self.q0 = np.zeros(n) if q0 is None else np.asarray(q0, dtype=float).copy()
        if f is None:
            f = np.zeros(n)
        if callable(f):
            self._f = f
        else:
            f = np.asarray(f, dtype=float).copy()
            if f.shape != (n,):
                raise InputError(f"f has shape {f.shape}, expected ({n},)")
            self._f = lambda t, _f=f: _f
        self.stiffness_evaluations = 0

    def mass(self):
        return self.M

    def elastic_force(self, q):
        return -(self.K @ (np.asarray(q) - self.q0))

    def external_force(self, q, t):
        return np.asarray(self._f(t), dtype=float)

    def stiffness(self, q):
        self.stiffness_evaluations += 1
        return self.K

    def strain_energy(self, q):
        d = np.asarray(q) - self.q0
        return 0.5 * float(d @ (self.K @ d))


def chain_matrices(n: int, k: float = 1.0, m: float = 1.0, *, fixed_ends: str = "both"):
    """Mass and stiffness of ``n`` equal masses ``m`` joined by springs ``k``.

    ``fixed_ends``: ``"both"`` (a spring to the wall at each end; omega_j = 2 sqrt(k/m)
    sin(j pi / (2 (n+1)))), ``"left"`` (omega_j = 2 sqrt(k/m) sin((2j-1) pi / (2 (2n+1)))) or ``"none"``
    (free-free; omega_j = 2 sqrt(k/m) sin((j-1) pi / (2 n)), a rigid mode first). j = 1..n.
    """
    main = np.full(n, 2.0 * k)
    if fixed_ends == "left":
        main[-1] = k
    elif fixed_ends == "none":
        main[0] = main[-1] = k
        if n == 1:
            main[0] = 0.0
    elif fixed_ends != "both":
        raise InputError(f"fixed_ends = {fixed_ends!r} is not one of ['both', 'left', 'none']")
    off = np.full(n - 1, -k)
    K = sp.diags([off, main, off], [-1, 0, 1], format="csr")
    M = sp.identity(n, format="csr") * m
    return sp.csr_matrix(M), sp.csr_matrix(K)


def chain_frequencies(n: int, k: float = 1.0, m: float = 1.0, *, fixed_ends: str = "both") -> np.ndarray:
    """Exact circular frequencies (rad/s), ascending, of :func:`chain_matrices`."""
    j = np.arange(1, n + 1)
    w = 2.0 * np.sqrt(k / m)
    if fixed_ends == "both":
        return w * np.sin(j * np.pi / (2 * (n + 1)))
    if fixed_ends == "left":
        return w * np.sin((2 * j - 1) * np.pi / (2 * (2 * n + 1)))
    return w * np.sin((j - 1) * np.pi / (2 * n))


class DuffingChain:
    """Masses joined by hardening springs, force ``k1 d + k3 d^3`` per spring, ends tied to walls.

    ``n = 1`` is the Duffing oscillator ``m u'' + k1 u + k3 u^3 = f`` (a spring to one wall only).
    ``tangent``: ``"exact"`` or ``"fd"`` (central differences, like the ANCF model's tangent).
    ``f``: constant vector or callable ``f(t)``.
    """

    def __init__(self, n=1, k1=1.0, k3=0.0, m=1.0, f=None, *, tangent="exact"):
        self.n = int(n)
        self.k1 = float(k1)
        self.k3 = float(k3)
        self.m = float(m)
        self.q0 = np.zeros(self.n)
        self.tangent = tangent
        if f is None:
            f = np.zeros(self.n)
        if callable(f):
            self._f = f
        else:
            f = np.broadcast_to(np.asarray(f, dtype=float), (self.n,)).copy()
            self._f = lambda t, _f=f: _f
        self.stiffness_evaluations = 0

    def _stretches(self, q):
        # springs: wall-0, 0-1, ..., (n-2)-(n-1), and (n-1)-wall when n > 1
        q = np.asarray(q, dtype=float)
        if self.n == 1:
            return q.copy()
        return np.concatenate([[q[0]], np.diff(q), [-q[-1]]])

    def _scatter(self, s):
        # generalised force from spring tensions s (force on node i = s_{i+1} - s_i)
        if self.n == 1:
            return -s
        return s[1:] - s[:-1]

    def mass(self):
        return sp.identity(self.n, format="csr") * self.m

    def elastic_force(self, q):
        d = self._stretches(q)
        return self._scatter(self.k1 * d + self.k3 * d**3)

    def external_force(self, q, t):
        return np.asarray(self._f(t), dtype=float)

    def stiffness(self, q):
        self.stiffness_evaluations += 1
        if self.tangent == "fd":
            return finite_difference_stiffness(self.elastic_force, q)
        d = self._stretches(q)
        ks = self.k1 + 3.0 * self.k3 * d**2
        if self.n == 1:
            return sp.csr_matrix(ks.reshape(1, 1))
        main = ks[:-1] + ks[1:]
        off = -ks[1:-1]
        return sp.diags([off, main, off], [-1, 0, 1], format="csr")

    def strain_energy(self, q):
        d = self._stretches(q)
        return float(np.sum(0.5 * self.k1 * d**2 + 0.25 * self.k3 * d**4))


class VonMisesTruss:
    """The two-bar (von Mises) truss: a symmetric shallow arch that snaps through.

    Two bars of axial stiffness EA from supports at (-L, 0) and (L, 0) meet at the apex (0, H). Free
    coordinates q = (u, w): the apex moves to (u, H - w) (w positive downwards); the load P acts
    downwards at the apex. With the Green-Lagrange strain eps = (l^2 - L0^2) / (2 L0^2) and a
    Saint-Venant-Kirchhoff bar (U = EA L0 eps^2 / 2 each, L0^2 = L^2 + H^2), symmetric equilibrium
    (u = 0) is exactly::

        P(w) = EA / L0^3 * w (w - H) (w - 2 H)

    with the limit point at w = H (1 - 1/sqrt(3)), P_lim = 2 EA H^3 / (3 sqrt(3) L0^3), the
    unloaded flat position at w = H and the inverted one at w = 2 H. The horizontal stiffness stays
    positive for H^2 < 2 L^2, so the symmetric path has no bifurcation.
    """

    def __init__(self, EA=1.0, L=1.0, H=0.1, P=1.0, m=1.0):
        self.EA, self.L, self.H, self.P, self.m_apex = float(EA), float(L), float(H), float(P), float(m)
        self.L0 = float(np.hypot(L, H))
        self.n = 2
        self.q0 = np.zeros(2)

    # analytic curve -------------------------------------------------------------------------------
    def load(self, w):
        """P(w) on the symmetric branch."""
        w = np.asarray(w, dtype=float)
        return self.EA / self.L0**3 * w * (w - self.H) * (w - 2.0 * self.H)

    @property
    def limit_load(self) -> float:
        return 2.0 * self.EA * self.H**3 / (3.0 * np.sqrt(3.0) * self.L0**3)

    @property
    def limit_deflection(self) -> float:
        return self.H * (1.0 - 1.0 / np.sqrt(3.0))

    # contract -------------------------------------------------------------------------------------
    def _bars(self, q):
        u, w = float(q[0]), float(q[1])
        dx = np.array([self.L + u, u - self.L])  # apex minus support, x
        dy = self.H - w  # apex minus support, y (both bars)
        eps = (dx**2 + dy**2 - self.L0**2) / (2.0 * self.L0**2)
        return dx, dy, eps

    def mass(self):
        return sp.identity(2, format="csr") * self.m_apex

    def strain_energy(self, q):
        _, _, eps = self._bars(q)
        return float(np.sum(0.5 * self.EA * self.L0 * eps**2))

    def elastic_force(self, q):
        dx, dy, eps = self._bars(q)
        c = self.EA / self.L0  # dU/dq = EA L0 eps d eps/dq, d eps/du = dx/L0^2, d eps/dw = -dy/L0^2
        dUdu = np.sum(c * eps * dx)
        dUdw = np.sum(c * eps * (-dy))
        return -np.array([dUdu, dUdw])

    def external_force(self, q, t):
        return np.array([0.0, self.P])

    def stiffness(self, q):
        dx, dy, eps = self._bars(q)
        c = self.EA / self.L0
        # d2U/dqi dqj = EA L0 (deps/dqi deps/dqj + eps d2eps/dqi dqj)
        de = np.stack([dx, -np.full(2, dy)]) / self.L0**2  # (2 dofs, 2 bars)
        K = np.zeros((2, 2))
        for b in range(2):
            K += self.EA * self.L0 * np.outer(de[:, b], de[:, b]) + c * eps[b] * np.eye(2)
        return sp.csr_matrix(K)
