"""Beam properties of a composite cross-section by thin-walled laminate theory, and of a windIO blade's
sections from the file's own layup and airfoils (no ANCF mesh, no element): docs/windio.md, "The
file's layup integrated over the file's section".

Walls
    A section is a set of walls. A wall is a reference line (a polyline in the section plane, m) with a
    laminate laid to one side of it (``side = "left"`` of the direction of travel, ``"right"``, or
    ``"centre"``: the laminate's mid-plane on the line). A blade's skin is laid inward of the outer mould
    line: walked counter-clockwise (suction-side TE over the LE to the pressure-side TE, windIO's nd
    direction, in a frame with the chord along +x from the LE and the suction side at +y) the inside is on
    the left.

Axial modulus of a ply in a laminate (``modulus``)
    A beam section carries the axial stress of each ply along the span (the laminate's x axis, the
    fibre angle measured from it). With the laminate's in-plane membrane resultants across the wall and
    in shear free (N_s = N_xs = 0, the thin-walled beam's assumption), a unit axial strain gives the
    laminate strains eps = A^-1 e_1 / (A^-1)_11, ply k carries sigma_x,k = (Qbar_k eps)_1, and the
    laminate's A11* = 1 / (A^-1)_11 = sum_k h_k sigma_x,k: ``"laminate"`` (default), each ply's stress at
    its own depth. ``"ply"``: each ply free on its own, E_x,k = 1 / (Qbar_k^-1)_11 (the off-axis modulus).
    ``"restrained"``: Qbar_k,11 (transverse and shear strains held at zero).

Area of a ply
    At depth d from the reference line along the wall's normal n (into the laminate) the ply's length
    around the section is (1 - kappa d) ds, kappa the reference line's curvature (positive where n points
    to its centre of curvature: a convex outer mould line with the plies inside). Exact for a circular
    tube; ``curvature=False`` drops it (flat plies). |kappa| is limited to 1 / h (h the laminate's
    thickness) as in materials/windio_layup.py, so the factor stays positive where a laminate fills a
    sharp nose.

Integrals (per wall segment, exact in the thickness, the segment straight)
    EA = sum E*_k A_k, the elastic centre c = sum E*_k int q dA / EA, the bending tensor
    EI = sum E*_k int (q - c)(q - c)^T dA with the ply's own spread across the wall (n n^T int d^2) and
    along the segment (t t^T ds^2 / 12) included; the same with the densities for the mass per length,
    the mass centre and the mass moments of inertia per length. Principal axes from the eigenvectors of
    EI about c. Torsion is not computed.

Solids
    A filled region (``Solid``: a polygon of one material along the span, e.g. the trailing-edge filler
    a cross-section code puts into the wedge between the skins) by Green's theorem (exact for the
    polygon), less the area of the walls it encloses (``holes``: their plies counted with the solid's
    material and subtracted, so the walls keep their own materials).
"""
from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError

log = logging.getLogger(__name__)

MODULUS_RULES = ("laminate", "ply", "restrained")
SIDES = ("left", "right", "centre")


@dataclass(frozen=True)
class Wall:
    """One wall of a thin-walled section.

    Parameters
    ----------
    points : (n + 1, 2) array
        The reference line, m.
    plies : sequence of (Ply, thickness m, fibre angle deg)
        The laminate from the reference line outward into the wall (for ``side = "centre"`` from one face
        to the other, the left face first).
    side : {"left", "right", "centre"}
        Where the laminate lies relative to the line's direction of travel.
    curvature : (n,) array, optional
        Curvature of the reference line at each segment, 1/m, positive where the line turns left; by
        default from the polyline's turning angles.
    name : str
    max_depth : (n,) array, optional
        Per segment, the depth (m, from the reference line) beyond which the laminate is cut off (where
        it would run into the opposite wall: ``"left"`` / ``"right"`` walls only).
    """

    points: np.ndarray
    plies: tuple
    side: str = "left"
    curvature: np.ndarray | None = None
    name: str = ""
    max_depth: np.ndarray | None = None

    def __post_init__(self):
        if self.side not in SIDES:
            raise InputError(f"wall {self.name!r}: side = {self.side!r} is not one of {list(SIDES)}")
        p = np.asarray(self.points, float)
        if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] < 2:
            raise InputError(f"wall {self.name!r}: points must be (n >= 2, 2), got {p.shape}")
        for ply, t, _ in self.plies:
            if not t > 0.0:
                raise InputError(f"wall {self.name!r}: ply {ply.name!r} thickness = {t} must be > 0")


def axial_moduli(plies, rule: str = "laminate") -> np.ndarray:
    """(n_plies,) axial modulus E*_k (Pa) of each ply of a laminate along its x axis (the span), by
    ``rule`` (module docstring): ``"laminate"`` sigma_x,k of a unit axial strain with N_s = N_xs = 0
    (membrane only: the A matrix; the extension-bending coupling B of an unsymmetric stack is not freed,
    the moments stay restrained), ``"ply"`` 1 / (Qbar_k^-1)_11, ``"restrained"`` Qbar_k,11."""
    if rule not in MODULUS_RULES:
        raise InputError(f"modulus = {rule!r} is not one of {list(MODULUS_RULES)}")
    Q = np.array([p.Qbar(a) for p, _, a in plies])
    if rule == "restrained":
        return Q[:, 0, 0].copy()
    if rule == "ply":
        return 1.0 / np.linalg.inv(Q)[:, 0, 0]
    h = np.array([t for _, t, _ in plies])
    A = np.einsum("k,kij->ij", h, Q)
    c = np.linalg.inv(A)[:, 0]
    eps = c / c[0]
    return Q[:, 0, :] @ eps


def free_depth(points: np.ndarray, normals: np.ndarray, contour: np.ndarray, skip: float = 1e-9,
               point_param=None, contour_param=None, window: float = 0.0) -> np.ndarray:
    """(m,) distance from each point along its unit normal to the first crossing of the closed polyline
    ``contour`` (n, 2) (inf where the ray leaves without one); crossings closer than ``skip`` (m) are
    ignored, and so are the contour segments whose parameter (``contour_param`` (n,), at their first
    point) lies within ``window`` of the point's (``point_param`` (m,)): the point's own wall, which a
    polyline of other vertices crosses close by."""
    A = np.asarray(contour, float)
    B = np.roll(A, -1, axis=0)
    e = B - A
    out = np.full(len(points), np.inf)
    for i0 in range(0, len(points), 512):
        P, n = points[i0:i0 + 512, None, :], normals[i0:i0 + 512, None, :]
        den = n[..., 0] * e[None, :, 1] - n[..., 1] * e[None, :, 0]
        AP = A[None] - P
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (AP[..., 0] * e[None, :, 1] - AP[..., 1] * e[None, :, 0]) / den
            u = (AP[..., 0] * n[..., 1] - AP[..., 1] * n[..., 0]) / den
        ok = (np.abs(den) > 1e-300) & (u >= 0.0) & (u <= 1.0) & (t > skip)
        if window > 0.0:
            ok &= np.abs(np.asarray(contour_param)[None, :] - np.asarray(point_param)[i0:i0 + 512, None]) >= window
        out[i0:i0 + 512] = np.where(ok, t, np.inf).min(axis=1)
    return out


def _turning_curvature(p: np.ndarray) -> np.ndarray:
    """(n,) curvature of a polyline's segments from its vertices' turning angles (left turn positive)."""
    d = np.diff(p, axis=0)
    ds = np.hypot(d[:, 0], d[:, 1])
    ang = np.arctan2(d[:, 1], d[:, 0])
    turn = np.angle(np.exp(1j * np.diff(ang)))  # at the interior vertices
    kv = turn / (0.5 * (ds[:-1] + ds[1:]))
    kv = np.concatenate([[kv[0] if kv.size else 0.0], kv, [kv[-1] if kv.size else 0.0]])
    return 0.5 * (kv[:-1] + kv[1:])


@dataclass
class SectionProperties:
    """Beam properties of a thin-walled section in the frame of its walls' points (m).

    ``EA`` N; ``centre`` the elastic (tension) centre; ``EI`` (2, 2) about it, N m^2, EI_ij =
    int E q_i q_j dA (EI[0, 0] = int E x^2 dA resists bending that displaces along x, EI[1, 1] along y);
    ``principal`` the two principal values (ascending) and ``principal_axes`` (2, 2) their unit axes as
    columns (the axis of the strain gradient: a principal value is int E (q . a)^2 dA); ``mass`` kg/m,
    ``mass_centre``, ``mass_inertia`` (2, 2) kg m about the mass centre (int rho q_i q_j dA);
    ``parts`` each wall's EA and bending tensor about the elastic centre, ``materials`` each ply
    material's area moments (6,) about the origin: area, int x, int y, int x^2, int x y, int y^2 (m^k).
    """

    EA: float
    centre: np.ndarray
    EI: np.ndarray
    principal: np.ndarray
    principal_axes: np.ndarray
    mass: float
    mass_centre: np.ndarray
    mass_inertia: np.ndarray
    parts: dict = field(default_factory=dict)
    materials: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Solid:
    """A filled region of one material (fibres along the span), m.

    Parameters
    ----------
    polygon : (n, 2) array
        Its boundary (either sense; the last point joins the first).
    ply : Ply
    holes : sequence of Wall
        Walls inside the polygon whose area is not filled (counted with their own plies elsewhere).
    name : str
    """

    polygon: np.ndarray
    ply: object
    holes: tuple = ()
    name: str = ""


def polygon_moments(p: np.ndarray) -> np.ndarray:
    """(6,) area, int x, int y, int x^2, int x y, int y^2 of a simple polygon (Green's theorem), m^k."""
    p = np.asarray(p, float)
    x, y = p[:, 0], p[:, 1]
    x1, y1 = np.roll(x, -1), np.roll(y, -1)
    c = x * y1 - x1 * y
    m = np.array([c.sum() / 2.0, ((x + x1) * c).sum() / 6.0, ((y + y1) * c).sum() / 6.0,
                  ((x * x + x * x1 + x1 * x1) * c).sum() / 12.0,
                  ((x * y1 + 2 * x * y + 2 * x1 * y1 + x1 * y) * c).sum() / 24.0,
                  ((y * y + y * y1 + y1 * y1) * c).sum() / 12.0])
    return m if m[0] >= 0.0 else -m


def _solid_moments(sd: Solid, rule: str, curvature: bool, geometry: dict | None = None):
    E = axial_moduli(((sd.ply, 1.0, 0.0),), rule)[0]
    geo = polygon_moments(sd.polygon)
    out = np.stack([E * geo, sd.ply.rho * geo])
    for w in sd.holes:
        same = Wall(w.points, tuple((sd.ply, t, 0.0) for _, t, _ in w.plies), w.side, w.curvature, w.name,
                    w.max_depth)
        out -= _wall_moments(same, rule, curvature)
    if geometry is not None:
        geometry[sd.ply.name] = geometry.get(sd.ply.name, 0.0) + out[1] / sd.ply.rho
    return out


def _wall_moments(w: Wall, rule: str, curvature: bool, geometry: dict | None = None):
    """(E-weighted, rho-weighted) zeroth, first and second area moments of a wall about the origin."""
    p = np.asarray(w.points, float)
    d = np.diff(p, axis=0)
    ds = np.hypot(d[:, 0], d[:, 1])
    keep = ds > 0.0
    t = d[keep] / ds[keep, None]
    mid = 0.5 * (p[:-1] + p[1:])[keep]
    ds = ds[keep]
    left = np.stack([-t[:, 1], t[:, 0]], axis=-1)
    kap = (np.asarray(w.curvature, float)[keep] if w.curvature is not None else _turning_curvature(p)[keep])
    h = sum(th for _, th, _ in w.plies)
    if w.side == "left":
        n, k, d0 = left, kap, 0.0
    elif w.side == "right":
        n, k, d0 = -left, -kap, 0.0
    else:
        n, k, d0 = left, kap, -0.5 * h
    if not curvature:
        k = np.zeros_like(k)
    k = np.clip(k, -1.0 / h, 1.0 / h)
    dmax = (np.full(ds.shape, np.inf) if w.max_depth is None or w.side == "centre"
            else np.asarray(w.max_depth, float)[keep])
    E = axial_moduli(w.plies, rule)
    out = np.zeros((2, 6))  # rows: E, rho; cols: m0, m1x, m1y, m2xx, m2xy, m2yy
    z = d0
    for (ply, th, _), Ek in zip(w.plies, E):
        z0, z1 = np.minimum(z, dmax), np.minimum(z + th, dmax)
        z = z + th
        i = [(z1 ** m - z0 ** m) / m for m in range(1, 5)]  # int d^(m-1) dd
        a0 = ds * (i[0] - k * i[1])   # int (1 - k d) dd ds
        a1 = ds * (i[1] - k * i[2])   # int d (1 - k d)
        a2 = ds * (i[2] - k * i[3])   # int d^2 (1 - k d)
        m1 = mid * a0[:, None] + n * a1[:, None]
        m2 = (np.einsum("s,si,sj->ij", a0, mid, mid) + np.einsum("s,si,sj->ij", a1, mid, n)
              + np.einsum("s,si,sj->ij", a1, n, mid) + np.einsum("s,si,sj->ij", a2, n, n)
              + np.einsum("s,si,sj->ij", a0 * ds ** 2 / 12.0, t, t))
        row = np.array([a0.sum(), *m1.sum(axis=0), m2[0, 0], m2[0, 1], m2[1, 1]])
        out[0] += Ek * row
        out[1] += ply.rho * row
        if geometry is not None:
            geometry[ply.name] = geometry.get(ply.name, 0.0) + row
    return out


def _about_centre(m: np.ndarray):
    m0 = m[0]
    c = np.array([m[1], m[2]]) / m0
    M2 = np.array([[m[3], m[4]], [m[4], m[5]]])
    return m0, c, M2 - m0 * np.outer(c, c)


def section_properties(walls, modulus: str = "laminate", curvature: bool = True) -> SectionProperties:
    """Thin-walled beam properties of the walls together (module docstring).

    Parameters
    ----------
    walls : sequence of Wall or Solid
    modulus : {"laminate", "ply", "restrained"}
        The ply axial modulus rule (:func:`axial_moduli`).
    curvature : bool
        Scale each ply's area by (1 - kappa d) (True) or take flat plies.

    Returns
    -------
    SectionProperties
    """
    if not walls:
        raise InputError("a section needs at least one wall")
    geometry: dict = {}
    per = [_solid_moments(w, modulus, curvature, geometry) if isinstance(w, Solid)
           else _wall_moments(w, modulus, curvature, geometry) for w in walls]
    tot = np.sum(per, axis=0)
    EA, c, EI = _about_centre(tot[0])
    mass, cm, J = _about_centre(tot[1])
    lam, vec = np.linalg.eigh(EI)
    parts = {}
    for w, m in zip(walls, per):
        e = m[0]
        M2 = np.array([[e[3], e[4]], [e[4], e[5]]])
        m1 = np.array([e[1], e[2]])
        about = M2 - np.outer(m1, c) - np.outer(c, m1) + e[0] * np.outer(c, c)
        key = w.name or f"wall{len(parts)}"
        prev = parts.get(key)
        parts[key] = {"EA": float(e[0]) + (prev["EA"] if prev else 0.0),
                      "EI": (about + (np.asarray(prev["EI"]) if prev else 0.0)).tolist()}
    return SectionProperties(float(EA), c, EI, lam, vec, float(mass), cm, J, parts,
                             {k: np.asarray(v) for k, v in geometry.items()})


def _membrane_shear(plies) -> float:
    """A66* = 1 / (A^-1)_33 of the plies' laminate (N/m): the in-plane shear stiffness per unit width
    with the axial and hoop resultants free."""
    A = sum(t * p.Qbar(a) for p, t, a in plies)
    return float(1.0 / np.linalg.inv(A)[2, 2])


def shear_stiffness(walls, modulus: str = "laminate", curvature: bool = True, web_segments: int = 40,
                    props: SectionProperties | None = None) -> dict:
    """Transverse shear stiffness (2, 2) of a thin-walled multi-cell section, N, by the shear flows of
    the walls (Solids are left out): for a shear force V, the axial force gradient of each wall segment is
    EA_seg (q_seg - c)^T EI^-1 V (bending theory), the segments' flows balance it at every vertex, and
    among all balanced flows the section takes the one of least complementary energy
    U = sum q^2 ds / (2 A66*) (which makes every cell's twist zero: V through the shear centre); the
    flexibility is F_ij = d^2 U / dV_i dV_j and the stiffness S = F^-1, in the walls' frame.

    Walls meet where their end points coincide (to 1e-6 of the section's size); a centred wall (a web)
    is subdivided into ``web_segments`` and its ends joined to the nearest vertex of the other walls.
    Returns ``{"S": (2, 2), "shear_centre": (2,), "flows": per-load (n_seg,) arrays, "resultant": (2, 2)
    the flows' force for each unit load (a check: +-identity)}``.
    """
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    wall_list = [w for w in walls if isinstance(w, Wall)]
    if len(wall_list) != len(walls):
        raise InputError("shear_stiffness: the section holds Solids (filled regions), which the shear "
                         "flows of thin walls do not cover; leave them out or use section_properties")
    bent = [w.name or "?" for w in wall_list if w.side == "centre" and len(w.points) > 2]
    if bent:
        raise InputError(f"shear_stiffness: the centred walls {bent} have more than two points; only "
                         "straight centred walls (webs) are supported")
    props = props or section_properties(walls, modulus, curvature)
    pts, segs, EAq, comp = [], [], [], []
    scale = max(np.ptp(np.concatenate([np.asarray(w.points) for w in wall_list]), axis=0))
    tol = 1e-6 * scale

    def vertex(p, snap=False):
        P = np.asarray(pts) if pts else np.zeros((0, 2))
        if P.size:
            d = np.hypot(*(P - p).T)
            if snap or d.min() <= tol:
                return int(np.argmin(d))
        pts.append(np.asarray(p, float))
        return len(pts) - 1

    order = sorted(range(len(wall_list)), key=lambda i: wall_list[i].side == "centre")
    for i in order:
        w = wall_list[i]
        p = np.asarray(w.points, float)
        if w.side == "centre":
            p = p[0] + np.linspace(0.0, 1.0, web_segments + 1)[:, None] * (p[-1] - p[0])
        # E-weighted area and centroid of each segment: a one-segment wall per segment
        ids = [vertex(p[0], snap=w.side == "centre")]
        ids += [vertex(x) for x in p[1:-1]]
        ids.append(vertex(p[-1], snap=w.side == "centre"))
        g66 = _membrane_shear(w.plies)
        for k in range(p.shape[0] - 1):
            ds = float(np.hypot(*(p[k + 1] - p[k])))
            if ds <= 0.0 or ids[k] == ids[k + 1]:
                continue
            kap = None if w.curvature is None else np.asarray([np.asarray(w.curvature, float)[min(k, len(w.curvature) - 1)]])
            dm = None if w.max_depth is None else np.asarray([np.asarray(w.max_depth, float)[min(k, len(w.max_depth) - 1)]])
            m = _wall_moments(Wall(p[k:k + 2], w.plies, w.side, kap, "", dm), modulus, curvature)[0]
            segs.append((ids[k], ids[k + 1]))
            EAq.append(np.array([m[1], m[2]]) - m[0] * props.centre)  # EA_seg (q_seg - c)
            comp.append(ds / g66)
    segs, EAq, comp = np.asarray(segs), np.asarray(EAq), np.asarray(comp)
    n_v, n_s = len(pts), len(segs)
    # flow q_j runs from segs[j, 0] to segs[j, 1]; at a vertex: sum(in) - sum(out) + source = 0, the
    # source half of each adjacent segment's axial force gradient
    rows = np.concatenate([segs[:, 1], segs[:, 0]])
    B = sp.csr_matrix((np.concatenate([np.ones(n_s), -np.ones(n_s)]), (rows, np.tile(np.arange(n_s), 2))),
                      shape=(n_v, n_s))
    EIinv = np.linalg.inv(props.EI)
    W = sp.diags(comp)
    # one vertex balance is redundant (the sources sum to zero): drop the last
    Bk = B[:-1]
    KKT = sp.bmat([[W, Bk.T], [Bk, None]], format="csc")
    lu = spla.splu(KKT)
    flows, F = [], np.zeros((2, 2))
    for j in range(2):
        V = np.zeros(2)
        V[j] = 1.0
        grad = EAq @ (EIinv @ V)  # (n_s,) axial force gradient of each segment per unit V
        src = np.zeros(n_v)
        np.add.at(src, segs[:, 0], 0.5 * grad)
        np.add.at(src, segs[:, 1], 0.5 * grad)
        sol = lu.solve(np.concatenate([np.zeros(n_s), -src[:-1]]))
        flows.append(sol[:n_s])
    for a in range(2):
        for b in range(2):
            F[a, b] = float(np.sum(flows[a] * flows[b] * comp))
    P = np.asarray(pts)
    mid = 0.5 * (P[segs[:, 0]] + P[segs[:, 1]])
    tang = P[segs[:, 1]] - P[segs[:, 0]]
    # shear centre: the point about which the flows of V_j have no moment: moment of q about the origin
    mom = [float(np.sum(fl * (mid[:, 0] * tang[:, 1] - mid[:, 1] * tang[:, 0]))) for fl in flows]
    resultant = np.array([np.sum(fl[:, None] * tang, axis=0) for fl in flows])  # rows: the unit loads
    # a force R_x at (x0, y0) has moment -y0 R_x about the origin, R_y has +x0 R_y: divide by the flows'
    # own resultants (their sign follows the source convention: -1 per unit load here)
    centre = np.array([mom[1] / resultant[1, 1], -mom[0] / resultant[0, 0]])
    return {"S": np.linalg.inv(F), "shear_centre": centre, "flows": flows, "resultant": resultant}
