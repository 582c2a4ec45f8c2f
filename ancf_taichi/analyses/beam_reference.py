"""A cross-check beam built only from a windIO blade's sectional properties (no shell, no Taichi).

A straight cantilever Euler-Bernoulli beam of the blade's length along its reference axis (prebend and
sweep are left out; the span coordinate is the arc length along the curved axis, as the file's grids are),
clamped at the root, bending in two directions with a twisted stiffness tensor:

- section frame (the file's ``elastic_properties``): the root frame of the reference axis turned by the
  local twist, x_s to the suction side, y_s to the trailing edge, z along the span (BeamDyn's frame), so
  K44 (about x_s) is the edgewise and K55 (about y_s) the flapwise bending stiffness, K45 their coupling,
  all about the reference axis. The schema's text calls K44 flapwise with x to the trailing edge; the
  IEA files' data say otherwise (outboard K44 > K55 and i_edge > i_flap, as edgewise exceeds flapwise
  for a section several times longer than thick, and cm_y, the offset along y, reaches 0.9 m: y runs
  along the chord), and the data are followed here;
- bending stiffness used: ``"condensed"`` (default) is the stiffness for pure bending with the other
  generalised forces zero, D = inv(C_bb) with C = inv(K) and bb the (K44, K45, K55) block, so the axial,
  shear and torsion couplings (K34, K35, K1x, K2x, K46, K56: offsets of the tension and shear centres)
  are condensed out instead of dropped; ``"diagonal"`` takes K44, K45, K55 as they are;
- in the section's (flap along x_s, edge along y_s) displacement pair the 2x2 tensor is
  [[K55, -K45], [-K45, K44]] (rotations theta_x = -w_y', theta_y = +w_x'), and it is turned into the
  root frame (u along x: flap at zero twist, v along y: edge) with the local twist,
  D_root = R(twist)^T D_sec R(twist), positive twist turning the section towards feather (leading edge
  upwind, to -x: the windIO and IEC sense); ``twist_sign = -1`` turns it the other way, and the spread
  between the two brackets what a wrong sign of the twist or of the K45 convention would cost
  (docs/windio.md); ``coupling = "none"`` solves flap (D_ff) and edge
  (D_ee) as two uncoupled beams without twist, the textbook estimate;
- mass: the file's mass per length for both directions; the centre-of-mass offsets (which couple
  torsion) and the rotary inertia are left out (Euler-Bernoulli).

Discretisation: Hermite cubic elements (w, w' per node and direction), the sectional properties
interpolated linearly from the file's grid at four Gauss points per element, the consistent mass matrix,
and the generalised symmetric eigenproblem solved by :func:`scipy.linalg.eigh`. A mode is called flapwise
when its tip displacement is mostly along the root x axis (out of the rotor plane at zero pitch) and
edgewise otherwise.

Command: ``python -m ancf_taichi.analyses.beam_reference IEA-15-240-RWT IEA-22-280-RWT`` prints the
frequencies, the mass and a convergence table (docs/windio.md).
"""
from __future__ import annotations

import argparse
import logging
import sys
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from ..errors import InputError, check_choice, check_int

log = logging.getLogger(__name__)

_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(4)
_GAUSS_X = 0.5 * (_GAUSS_X + 1.0)
_GAUSS_W = 0.5 * _GAUSS_W


def _hermite(xi, h):
    """Hermite cubic shape functions on [0, 1] and their second derivatives in s (element length h)."""
    N = np.stack([1 - 3 * xi**2 + 2 * xi**3, h * (xi - 2 * xi**2 + xi**3), 3 * xi**2 - 2 * xi**3,
                  h * (-xi**2 + xi**3)], axis=-1)
    B = np.stack([-6 + 12 * xi, h * (-4 + 6 * xi), 6 - 12 * xi, h * (-2 + 6 * xi)], axis=-1) / h**2
    return N, B


def cantilever_modes(s_nodes, bending, mass, n_modes: int = 6):
    """Natural frequencies of a clamped-free Euler-Bernoulli beam with Hermite cubic elements.

    Parameters
    ----------
    s_nodes : (n + 1,) array
        Node positions along the beam, m; the first is clamped.
    bending : callable
        ``bending(s)`` for an array of positions returns (len(s), d, d) bending stiffness tensors, N m^2,
        for d = 1 (one plane) or 2 (two coupled bending directions).
    mass : callable
        ``mass(s)`` returns the mass per length, kg/m.
    n_modes : int
        Number of modes returned.

    Returns
    -------
    freqs : (n_modes,) array
        Hz, ascending.
    shapes : (n + 1, d, n_modes) array
        Nodal displacements of each mode (mass-normalised), per direction.
    """
    s_nodes = np.asarray(s_nodes, float)
    ne = s_nodes.size - 1
    h = np.diff(s_nodes)
    sg = s_nodes[:-1, None] + h[:, None] * _GAUSS_X[None, :]            # (ne, g)
    D = np.asarray(bending(sg.ravel())).reshape(ne, _GAUSS_X.size, *np.shape(bending(sg[0, :1]))[1:])
    d = D.shape[-1]
    m = np.asarray(mass(sg.ravel())).reshape(ne, -1)
    ndof = (ne + 1) * 2 * d
    K = np.zeros((ndof, ndof))
    M = np.zeros((ndof, ndof))
    for e in range(ne):
        N, B = _hermite(_GAUSS_X, h[e])                                  # (g, 4)
        w = _GAUSS_W * h[e]
        kb = np.einsum("g,gab,gi,gj->aibj", w, D[e], B, B)              # (d, 4, d, 4)
        mb = np.einsum("g,g,gi,gj->ij", w, m[e], N, N)
        for a in range(d):
            ia = [e * 2 * d + 2 * a, e * 2 * d + 2 * a + 1, (e + 1) * 2 * d + 2 * a, (e + 1) * 2 * d + 2 * a + 1]
            M[np.ix_(ia, ia)] += mb
            for b in range(d):
                ib = [e * 2 * d + 2 * b, e * 2 * d + 2 * b + 1, (e + 1) * 2 * d + 2 * b,
                      (e + 1) * 2 * d + 2 * b + 1]
                K[np.ix_(ia, ib)] += kb[a, :, b, :]
    free = slice(2 * d, ndof)                                           # clamp: w, w' of node 0
    n_modes = min(n_modes, ndof - 2 * d)
    lam, vec = scipy.linalg.eigh(K[free, free], M[free, free], subset_by_index=[0, n_modes - 1])
    full = np.zeros((ndof, n_modes))
    full[free] = vec
    shapes = full.reshape(ne + 1, d, 2, n_modes)[:, :, 0, :]
    return np.sqrt(np.maximum(lam, 0.0)) / (2 * np.pi), shapes


def section_bending(K6, kind: str = "condensed"):
    """The (flap, edge) bending stiffness pair of sectional 6x6 matrices, in the section frame.

    Parameters
    ----------
    K6 : (..., 6, 6) array
        Sectional stiffness about the reference axis (windIO order: shear x, shear y, axial, bending about
        x = edgewise, bending about y = flapwise, torsion; x_s to the suction side, y_s to the TE).
    kind : {"condensed", "diagonal"}
        ``"condensed"``: D = inv(C_bb), C = inv(K) over the entries with a non-zero diagonal (the bending
        stiffness with the other generalised forces zero); ``"diagonal"``: K44, K45, K55 as given.

    Returns
    -------
    (..., 2, 2) array
        [[EI_flap, EI_fe], [EI_fe, EI_edge]] for the displacement pair (w_flap along x_s, w_edge along
        y_s), N m^2: [[K55, -K45], [-K45, K44]] after condensation; the coupling carries the sign of
        theta_x = -w_y'.
    """
    K6 = np.asarray(K6, float)
    if kind == "diagonal":
        Kbb = K6[..., 3:5, 3:5]
    else:
        active = np.flatnonzero(np.all(np.diagonal(K6, axis1=-2, axis2=-1).reshape(-1, 6) > 0, axis=0))
        if 3 not in active or 4 not in active:
            raise InputError("elastic_properties.stiffness_matrix: K44 and K55 must be positive")
        sub = K6[..., active[:, None], active[None, :]]
        C = np.linalg.inv(sub)
        pos = [int(np.flatnonzero(active == 3)[0]), int(np.flatnonzero(active == 4)[0])]
        Kbb = np.linalg.inv(C[..., pos][..., pos, :])
    D = np.empty_like(Kbb)
    D[..., 0, 0] = Kbb[..., 1, 1]
    D[..., 1, 1] = Kbb[..., 0, 0]
    D[..., 0, 1] = D[..., 1, 0] = -Kbb[..., 0, 1]
    return D


@dataclass
class BeamResult:
    """Frequencies (Hz) with their labels ("flap" or "edge"), mode shapes, the mass (kg) and its span-wise
    distribution of a blade's cross-check beam."""

    turbine: str
    length: float
    n_elements: int
    frequencies: np.ndarray
    labels: list[str]
    s_nodes: np.ndarray
    shapes: np.ndarray
    mass: float
    mass_grid: np.ndarray
    mass_per_length: np.ndarray

    def first(self, label: str) -> float:
        """The lowest frequency with that label, Hz."""
        for f, lab in zip(self.frequencies, self.labels):
            if lab == label:
                return float(f)
        return float("nan")


def blade_beam(blade, n_elements: int = 60, n_modes: int = 6, stiffness: str = "condensed",
               coupling: str = "twist", twist_sign: float = 1.0) -> BeamResult:
    """The cross-check beam of a :class:`~ancf_taichi.geometry.windio_blade.BladeDescription`.

    Parameters
    ----------
    blade : BladeDescription
        Must carry ``elastic`` (the file's elastic_properties).
    n_elements : int
        Hermite elements along the span (equal length).
    stiffness : {"condensed", "diagonal"}
        See :func:`section_bending`.
    coupling : {"twist", "none"}
        ``"twist"``: flap and edge coupled through the twisted stiffness tensor in the root frame;
        ``"none"``: two uncoupled beams (flap D_ff, edge D_ee) in the section frame.
    twist_sign : float
        +1 or -1, the sense of the twist rotation (the file's convention sets it; the sensitivity is
        reported in docs/windio.md).
    """
    n_elements = check_int("beam.n_elements", n_elements, 1, 10000)
    check_choice("beam.stiffness", stiffness, ["condensed", "diagonal"])
    check_choice("beam.coupling", coupling, ["twist", "none"])
    ep = file_elastic(blade)
    L = blade.length
    Dsec_file = section_bending(ep.stiffness, stiffness)                 # (n, 2, 2) on the stiffness grid

    def Dsec(s):
        x = np.asarray(s) / L
        return np.stack([[np.interp(x, ep.stiffness_grid, Dsec_file[:, a, b]) for b in range(2)]
                         for a in range(2)]).transpose(2, 0, 1)

    def mass(s):
        return np.interp(np.asarray(s) / L, ep.inertia_grid, ep.mass)

    s_nodes = np.linspace(0.0, L, n_elements + 1)
    if coupling == "none":
        ff, sf = cantilever_modes(s_nodes, lambda s: Dsec(s)[:, :1, :1], mass, n_modes)
        fe, se = cantilever_modes(s_nodes, lambda s: Dsec(s)[:, 1:, 1:], mass, n_modes)
        freqs = np.concatenate([ff, fe])
        labels = ["flap"] * ff.size + ["edge"] * fe.size
        z = np.zeros_like(sf)
        shapes = np.concatenate([np.concatenate([sf, z], axis=1), np.concatenate([z, se], axis=1)], axis=2)
        order = np.argsort(freqs)[:n_modes]
        freqs, shapes, labels = freqs[order], shapes[:, :, order], [labels[i] for i in order]
    else:
        def Droot(s):
            # section pair (w_flap along x_s, w_edge along y_s) = R (u, v), u along the root x (suction side,
            # downwind), v along the root y (TE); at zero twist x_s = x and y_s = y. Positive twist turns
            # the section towards feather (leading edge upwind, to -x), so y_s = (sin, cos), x_s = (cos, -sin)
            th = twist_sign * np.radians(blade.twist(np.asarray(s) / L))
            c, sn = np.cos(th), np.sin(th)
            R = np.stack([np.stack([c, -sn], -1), np.stack([sn, c], -1)], -2)   # (n, 2, 2)
            return np.einsum("nia,nij,njb->nab", R, Dsec(s), R)
        freqs, shapes = cantilever_modes(s_nodes, Droot, mass, n_modes)
        tip = shapes[-1]                                                 # (2, n_modes): u, v
        labels = ["flap" if abs(tip[0, k]) >= abs(tip[1, k]) else "edge" for k in range(freqs.size)]
    total = float(np.trapezoid(ep.mass, ep.inertia_grid * L))
    log.debug("%s beam, %d elements (%s, %s): %s Hz", blade.turbine, n_elements, stiffness, coupling,
              np.round(freqs, 4))
    return BeamResult(blade.turbine, L, n_elements, freqs, labels, s_nodes, shapes, total,
                      ep.inertia_grid * L, ep.mass)


def southwell_coefficient(beam: BeamResult, mode: int, hub_radius: float = 0.0) -> float:
    """Rayleigh estimate of the Southwell coefficient k of a beam mode, omega^2 = omega0^2 + k Omega^2,
    the rotor axis along the root's u (flapwise; v in the rotor plane)::

        k = int T |phi'|^2 ds / int m |phi|^2 ds - int m phi_v^2 ds / int m |phi|^2 ds,
        T(s) = int_s^L m(r) (r0 + r) dr        (centrifugal tension per unit Omega^2, N / (rad/s)^2)

    the stress stiffening of the centrifugal tension less the spin softening of the in-plane component
    (first order in Omega^2, exact as Omega -> 0). Uniform cantilever, first mode: 1.1925 at r0 = 0
    (published 1.193), slope 1.57 per r0 / L.
    """
    s = beam.s_nodes
    phi = beam.shapes[:, :, mode]
    m = np.interp(s, beam.mass_grid, beam.mass_per_length)
    seg = 0.5 * (m[1:] * (hub_radius + s[1:]) + m[:-1] * (hub_radius + s[:-1])) * np.diff(s)
    T = np.concatenate([np.cumsum(seg[::-1])[::-1], [0.0]])
    d = np.gradient(phi, s, axis=0)
    mass = np.trapezoid(m * np.sum(phi ** 2, axis=1), s)
    return float((np.trapezoid(T * np.sum(d ** 2, axis=1), s) - np.trapezoid(m * phi[:, 1] ** 2, s)) / mass)


def flapwise_weight_deflection(blade, g: float = 9.81, n: int = 4001, twist_sign: float = 1.0) -> np.ndarray:
    """Tip deflection (u, v) of the clamped beam under its own weight acting flapwise (along the root
    frame's -x, towards the pressure side), m: u along -x (positive in the load's direction), v along -y
    (the basis in which the twisted tensor's coupling has the sign of the ANCF shell's, whose TE tip moves
    to +y: tests/test_windio_case.py compares -u_y with v).

    Statically determinate: the bending moment of the distributed load q = g m(s) about the section at s
    is M(s) = int_s^L q(xi) (xi - s) dxi (about the edgewise axis), the curvature vector
    kappa = D_root(s)^-1 [M, 0] with the twisted condensed bending tensor of :func:`blade_beam`, and
    w_tip = int_0^L kappa(s) (L - s) ds (unit-load theorem), trapezoid rule on ``n`` points.
    """
    ep, L, s, x, Droot = _span_grid(blade, n, twist_sign)
    q = g * np.interp(x, ep.inertia_grid, ep.mass)
    # M(s) = int_s^L q (xi - s) dxi = (int_s^L q xi) - s (int_s^L q), by cumulative trapezoids from the tip
    M = _tail(q * s, s) - s * _tail(q, s)
    kappa = np.linalg.solve(Droot, np.stack([M, np.zeros_like(M)], axis=1)[..., None])[..., 0]
    return np.array([np.trapezoid(kappa[:, k] * (L - s), s) for k in range(2)])


def file_elastic(blade, purpose: str = "the cross-check beam"):
    """The file's elastic_properties (sectional 6x6 stiffness and inertia), or a one-line InputError
    saying the blade has none to build ``purpose`` from."""
    if blade.elastic is None:
        raise InputError(f"geometry.file = '{blade.source or blade.turbine}': the blade has no "
                         f"elastic_properties (sectional 6x6 matrices) to build {purpose} from")
    return blade.elastic


def _span_grid(blade, n: int, twist_sign: float):
    """(elastic properties, L, s (n,) m, x = s / L, the root-frame bending tensor (n, 2, 2)) of the
    statically determinate tip-deflection integrals."""
    ep = file_elastic(blade)
    L = blade.length
    s = np.linspace(0.0, L, n)
    x = s / L
    return ep, L, s, x, _root_frame_bending(blade, x, twist_sign)


def _root_frame_bending(blade, x: np.ndarray, twist_sign: float = 1.0) -> np.ndarray:
    """(n, 2, 2) condensed bending tensor of the file's sections at the span positions x, turned from the
    section frame into the root frame by the local twist."""
    ep = blade.elastic
    D = section_bending(ep.stiffness, "condensed")
    Ds = np.stack([[np.interp(x, ep.stiffness_grid, D[:, a, b]) for b in range(2)] for a in range(2)]
                  ).transpose(2, 0, 1)
    th = twist_sign * np.radians(blade.twist(x))
    c, sn = np.cos(th), np.sin(th)
    R = np.stack([np.stack([c, -sn], -1), np.stack([sn, c], -1)], -2)
    return np.einsum("nia,nij,njb->nab", R, Ds, R)


def _tail(f: np.ndarray, s: np.ndarray) -> np.ndarray:
    """int_s^L f dxi at every s (cumulative trapezoids from the tip), f (n, ...)."""
    seg = 0.5 * (f[1:] + f[:-1]) * np.diff(s).reshape(-1, *([1] * (f.ndim - 1)))
    return np.concatenate([np.cumsum(seg[::-1], axis=0)[::-1], np.zeros((1, *f.shape[1:]))])


def static_tip_deflection(blade, line_load, n: int = 4001, twist_sign: float = 1.0,
                          curved: bool = True) -> np.ndarray:
    """Linear tip displacement (ux, uy, uz) of the clamped beam under a distributed dead load, m (root
    frame).

    ``line_load(x)``: force per unit length (N/m), (n, 3) in the root frame, at the non-dimensional span
    positions x (e.g. gravity: ``lambda x: mass(x)[:, None] * g``). The bending moment at the section s
    is M(s) = int_s^L (r(xi) - r(s)) x q(xi) dxi with r the file's reference axis (prebend and sweep
    included where ``curved``; else the straight axis (0, 0, s)), so a load along the span bends a prebent
    blade too. Its components about the root frame's x and y axes give the curvature through the twisted
    condensed bending tensor of :func:`flapwise_weight_deflection` (torsion and the axis' inclination
    neglected), and the tip displacement along e is int kappa . M_e ds with M_e the moment of a unit tip
    force along e (unit-load theorem). For a straight uniform beam: q L^4 / (8 EI) for a uniform q.
    """
    _, L, s, x, Droot = _span_grid(blade, n, twist_sign)
    if curved:
        r = np.stack([np.interp(x, blade.span_grid, blade.reference_axis[:, k]) for k in range(3)], axis=1)
        r = r - r[:1]
    else:
        r = np.stack([np.zeros(n), np.zeros(n), s], axis=1)
    q = np.asarray(line_load(x), float).reshape(n, 3)
    M = _tail(np.cross(r, q), s) - np.cross(r, _tail(q, s))

    def basis(Mv):  # the moments of deflections along -x and -y: the (u, v) of flapwise_weight_deflection
        return np.stack([-Mv[:, 1], Mv[:, 0]], axis=1)

    kappa = np.linalg.solve(Droot, basis(M)[..., None])[..., 0]
    u = np.zeros(3)
    for k in range(3):
        e = np.zeros(3)
        e[k] = 1.0
        Me = np.cross(r[-1:] - r, e[None, :])
        u[k] = np.trapezoid(np.sum(kappa * basis(Me), axis=1), s)
    return u


def gravity_tip_deflection(blade, gravity, **kw) -> np.ndarray:
    """:func:`static_tip_deflection` under the file's mass per length in the gravity field ``gravity``
    (m/s^2, root frame)."""
    ep = blade.elastic
    g = np.asarray(gravity, float).reshape(3)
    return static_tip_deflection(blade, lambda x: np.interp(x, ep.inertia_grid, ep.mass)[:, None] * g, **kw)


# published values of the blade alone, clamped at the root
PUBLISHED = {
    "IEA-15-240-RWT": {"source": "Gaertner et al. 2020, NREL/TP-5000-75698, Table 2.1",
                       "flap": 0.555, "edge": 0.642, "mass": 65250.0},
}


def comparison_table(names, n_elements: int = 60) -> str:
    """The table of docs/windio.md: mass and first flap and edge frequencies of each named turbine's blade
    for the beam variants, with the published values and a convergence study of the default variant."""
    from ..geometry.windio_blade import load_blade
    lines = []
    for name in names:
        blade = load_blade(name)
        pub = PUBLISHED.get(blade.turbine, {})
        lines.append(f"## {blade.turbine}  (file: {name}; blade length along the reference axis "
                     f"{blade.length:.3f} m; {blade.elastic.stiffness_grid.size} stiffness stations)")
        r = blade_beam(blade, n_elements)
        lines.append(f"mass from the file's mass per length (trapezoid): {r.mass:,.0f} kg"
                     + (f"; published {pub['mass']:,.0f} kg ({100 * (r.mass / pub['mass'] - 1):+.1f} %)"
                        if pub else ""))
        quarters = np.linspace(0.0, r.length, 5)
        s_fine = np.linspace(0.0, r.length, 4001)
        m_fine = np.interp(s_fine, r.mass_grid, r.mass_per_length)
        parts = [np.trapezoid(m_fine[(s_fine >= a) & (s_fine <= b)], s_fine[(s_fine >= a) & (s_fine <= b)])
                 for a, b in zip(quarters[:-1], quarters[1:])]
        s_cm = np.trapezoid(m_fine * s_fine, s_fine) / np.trapezoid(m_fine, s_fine)
        lines.append("mass by quarter of the span (root to tip): " + ", ".join(f"{p:,.0f}" for p in parts)
                     + f" kg; span-wise centre of mass {s_cm:.2f} m from the root")
        lines.append("| variant | flap 1 (Hz) | edge 1 (Hz) | flap 2 (Hz) | f1..f6 (Hz) |")
        lines.append("|---|---|---|---|---|")
        for label, kw in [("condensed, twist-coupled (default)", {}),
                          ("condensed, twist sign flipped", {"twist_sign": -1.0}),
                          ("K44/K45/K55 as given, twist-coupled", {"stiffness": "diagonal"}),
                          ("condensed, uncoupled (no twist)", {"coupling": "none"})]:
            rr = blade_beam(blade, n_elements, **kw)
            flaps = [f for f, lab in zip(rr.frequencies, rr.labels) if lab == "flap"]
            lines.append(f"| {label} | {rr.first('flap'):.4f} | {rr.first('edge'):.4f} | "
                         f"{flaps[1] if len(flaps) > 1 else float('nan'):.4f} | "
                         + " ".join(f"{f:.3f}{lab[0]}" for f, lab in zip(rr.frequencies, rr.labels)) + " |")
        if pub:
            lines.append(f"| published ({pub['source']}) | {pub['flap']:.3f} | {pub['edge']:.3f} | | |")
            lines.append(f"default against published: flap {100 * (r.first('flap') / pub['flap'] - 1):+.2f} %, "
                         f"edge {100 * (r.first('edge') / pub['edge'] - 1):+.2f} %")
        lines.append("convergence (default variant): elements, flap 1, edge 1, f6 (Hz)")
        for n in (10, 20, 40, 80, 160):
            rr = blade_beam(blade, n)
            lines.append(f"  {n:4d}  {rr.first('flap'):.5f}  {rr.first('edge'):.5f}  {rr.frequencies[-1]:.5f}")
        lines.append("")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m ancf_taichi.analyses.beam_reference",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("turbines", nargs="*", default=["IEA-15-240-RWT", "IEA-22-280-RWT"],
                        help="windIO files or names of turbines shipped with windio")
    parser.add_argument("--elements", type=int, default=60)
    args = parser.parse_args(argv)
    try:
        sys.stdout.write(comparison_table(args.turbines, args.elements) + "\n")
    except InputError as exc:
        sys.stderr.write(f"error: {exc}\n")
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
