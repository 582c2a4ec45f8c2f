"""A Timoshenko cross-check beam of a windIO blade: beam_reference.py's straight, twist-coupled cantilever
with the shear flexibility of the file's 6x6 (K11, K22, K12) added (docs/windio.md, "Shear deformation").

Energy per length: 1/2 phi'^T D phi' + 1/2 (w' - phi)^T S (w' - phi), w = (w_flap, w_edge) the
displacement pair along the section axes turned into the root frame with the twist (as
beam_reference.blade_beam does), phi the pair of section rotations, D the condensed bending tensor
(beam_reference.section_bending), S = [[K11, K12], [K12, K22]] the file's shear stiffness (shear along x_s
to the suction side and y_s to the TE), both turned with the twist. Two-node elements, linear in w and
phi, the bending term with two Gauss points and the shear term with one (reduced integration, no shear
locking); mass: the file's mass per length on w (consistent), optionally the rotary inertia
diag(i_flap, i_edge) on phi. ``shear = False`` replaces S by a penalty 1e2 tr(D) / h^2 (the
Euler-Bernoulli limit to about 1e-2 h^2 / L^2, to compare like with like at the same discretisation). Shear-torsion and extension couplings of the file's
matrix are left out.
"""
from __future__ import annotations

import numpy as np
import scipy.linalg

from ..errors import check_int

from .beam_reference import file_elastic, section_bending

PENALTY = 1e2  # the Euler-Bernoulli limit's shear stiffness: PENALTY tr(D) / h^2 (h the element length)


def _section_data(blade, twist_sign: float = 1.0):
    ep = file_elastic(blade, "the Timoshenko beam")
    L = blade.length
    D = section_bending(ep.stiffness, "condensed")
    Sg = np.stack([[ep.stiffness[:, 0, 0], ep.stiffness[:, 0, 1]], [ep.stiffness[:, 1, 0], ep.stiffness[:, 1, 1]]])
    Sg = Sg.transpose(2, 0, 1)

    def interp(table, x, grid):
        return np.array([[np.interp(x, grid, table[:, a, b]) for b in range(2)] for a in range(2)])

    def rot(s):
        th = twist_sign * np.radians(float(blade.twist(s / L)))
        c, sn = np.cos(th), np.sin(th)
        return np.array([[c, -sn], [sn, c]])

    def bending(s):
        R = rot(s)
        return R.T @ interp(D, s / L, ep.stiffness_grid) @ R

    def shear(s):
        R = rot(s)
        return R.T @ interp(Sg, s / L, ep.stiffness_grid) @ R

    def mass(s):
        return float(np.interp(s / L, ep.inertia_grid, ep.mass))

    def rotary(s):
        R = rot(s)
        J = np.diag([np.interp(s / L, ep.inertia_grid, ep.i_flap), np.interp(s / L, ep.inertia_grid, ep.i_edge)])
        return R.T @ J @ R

    return L, bending, shear, mass, rotary


def _assemble(blade, n_elements: int, shear: bool, rotary: bool, gravity=None):
    L, Dfun, Sfun, mfun, Jfun = _section_data(blade)
    x = np.linspace(0.0, L, n_elements + 1)
    nd = 4 * (n_elements + 1)  # per node: w_x, w_y, phi_x, phi_y
    K, M, F = np.zeros((nd, nd)), np.zeros((nd, nd)), np.zeros(nd)
    g = None if gravity is None else np.asarray(gravity, float)[:2]
    for e in range(n_elements):
        h = x[e + 1] - x[e]
        idx = np.arange(4 * e, 4 * e + 8)
        Ke, Me, Fe = np.zeros((8, 8)), np.zeros((8, 8)), np.zeros(8)
        for xi in (-1.0 / np.sqrt(3.0), 1.0 / np.sqrt(3.0)):
            s = x[e] + 0.5 * h * (1.0 + xi)
            N = np.array([0.5 * (1 - xi), 0.5 * (1 + xi)])
            Nw, Np, Bk = np.zeros((2, 8)), np.zeros((2, 8)), np.zeros((2, 8))
            for a in range(2):
                for c in range(2):
                    Nw[c, 4 * a + c] = N[a]
                    Np[c, 4 * a + 2 + c] = N[a]
                    Bk[c, 4 * a + 2 + c] = (-1.0 if a == 0 else 1.0) / h
            Ke += 0.5 * h * Bk.T @ Dfun(s) @ Bk
            Me += 0.5 * h * mfun(s) * Nw.T @ Nw
            if rotary:
                Me += 0.5 * h * Np.T @ Jfun(s) @ Np
            if g is not None:
                Fe += 0.5 * h * mfun(s) * Nw.T @ g
        s = x[e] + 0.5 * h
        Bs = np.zeros((2, 8))
        for a in range(2):
            for c in range(2):
                Bs[c, 4 * a + c] = (-1.0 if a == 0 else 1.0) / h
                Bs[c, 4 * a + 2 + c] = -0.5
        S = Sfun(s) if shear else PENALTY * np.trace(Dfun(s)) / (h * h) * np.eye(2)
        Ke += h * Bs.T @ S @ Bs
        K[np.ix_(idx, idx)] += Ke
        M[np.ix_(idx, idx)] += Me
        F[idx] += Fe
    return K, M, F


def timoshenko_modes(blade, n_elements: int = 240, n_modes: int = 6, shear: bool = True,
                     rotary: bool = False) -> tuple[np.ndarray, list[str]]:
    """Natural frequencies (Hz) of the clamped Timoshenko beam and their labels ("flap" when the tip moves
    more along the root x than along y)."""
    n_elements = check_int("beam.n_elements", n_elements, 2, 20000)
    K, M, _ = _assemble(blade, n_elements, shear, rotary)
    f = slice(4, K.shape[0])
    n = K[f, f].shape[0]
    n_modes = min(n_modes, n // 2)
    # M is singular without rotary inertia: solve M v = mu K v for the largest mu = 1 / omega^2
    mu, vec = scipy.linalg.eigh(M[f, f], K[f, f], subset_by_index=[n - n_modes, n - 1])
    mu, vec = mu[::-1], vec[:, ::-1]
    freqs = np.sqrt(1.0 / mu) / (2.0 * np.pi)
    tip = vec[-4:-2]
    return freqs, ["flap" if abs(tip[0, k]) >= abs(tip[1, k]) else "edge" for k in range(freqs.size)]


def timoshenko_gravity_tip(blade, gravity, n_elements: int = 240, shear: bool = True) -> np.ndarray:
    """(2,) tip displacement (m, root x and y) of the straight clamped Timoshenko beam under its mass per
    length in the gravity field's x and y components (no moment arms from prebend or sweep)."""
    n_elements = check_int("beam.n_elements", n_elements, 2, 20000)
    K, _, F = _assemble(blade, n_elements, shear, False, gravity)
    f = slice(4, K.shape[0])
    u = np.linalg.solve(K[f, f], F[f])
    return u[-4:-2]
