"""Independent reference solutions for the verification tests (docs/verification.md).

Nothing here imports ``ancf_taichi``: every formula is written again from its source so that the tests
compare the package against numbers it does not compute itself.

* :func:`elastica` - inextensible cantilever under a dead transverse tip load (shooting on
  theta'' = -(P/EI) cos(theta)); checked against Mattiasson (1981) in the tests.
* :func:`naca4` - NACA 4-digit surface (Abbott and von Doenhoff 1959, Sec. 6.4), in the parameter u
  with xi = u^2 so that the leading edge is smooth.
* :func:`hermite` - the cubic Hermite curve of two end points and end gradients (the edge of an ANCF
  thin-plate element), written from the Hermite basis.
* :func:`thin_wall` - area and second moments of a closed thin-walled section given by a polyline
  (per unit wall thickness, exact for the polyline).
* :func:`ruled_area` - area of the twisted (untapered) ruled blade surface of Eqs 20-25 over a root
  section curve, by Gauss-Legendre quadrature; :func:`hermite_ruled_area` over a mesh's own Hermite
  section curves (:func:`mesh_root_section`), :func:`naca_ruled_area` over the exact profile.
* :func:`twisted_beam` - Euler-Bernoulli beam of the ruled, twisted blade (bending in two planes,
  section stiffness rotated and scaled along the span), Hermite beam elements: gravity deflection of the
  axis and the bending frequencies; :func:`blade_beam` builds it from a blade mesh's section curves.
* :func:`donnell_panel` - natural frequencies of a circular cylindrical panel with shear-diaphragm edges
  by Donnell-Mushtari shell theory, in-plane inertia kept (Leissa 1973, *Vibration of Shells*, NASA
  SP-288, Sec. 2.3).
"""
from __future__ import annotations

import math

import numpy as np

# Euler-Bernoulli cantilever: roots of 1 + cos(bL) cosh(bL) = 0
BETA_L = (1.875104068711961, 4.694091132974175, 7.854757438237613)


# ----------------------------------------------------------------------------------------------- elastica
def elastica(alpha: float) -> tuple[float, float, float]:
    """Cantilever of length 1 and EI = 1 under a dead tip load alpha = P L^2 / EI normal to its
    undeformed axis. Returns (-u/L, w/L, tip rotation in rad): the axial shortening and the transverse
    deflection of the tip, from theta'' = -alpha cos(theta), theta(0) = 0, theta'(1) = 0 by shooting on
    theta'(0) (Brent), DOP853 at rtol 1e-12."""
    from scipy.integrate import solve_ivp
    from scipy.optimize import brentq

    if alpha == 0.0:
        return 0.0, 0.0, 0.0

    def rhs(s, y):
        return [y[1], -alpha * math.cos(y[0]), math.cos(y[0]), math.sin(y[0])]

    def end(k0):
        sol = solve_ivp(rhs, (0.0, 1.0), [0.0, k0, 0.0, 0.0], rtol=1e-12, atol=1e-14, method="DOP853")
        return sol.y[:, -1]

    # theta'(0) = alpha x_tip lies in (0, alpha]: theta'(1) < 0 at k0 = 0 and >= 0 at k0 = alpha
    k0 = brentq(lambda k: end(k)[1], 0.0, alpha, xtol=1e-15, rtol=1e-14)
    th, _, x, z = end(k0)
    return 1.0 - x, z, th


# ----------------------------------------------------------------------------------------------- NACA
def naca4(designation: str, u, side: str, closed_te: bool = True):
    """(x, z) / chord of the upper or lower NACA 4-digit surface at parameter u in [0, 1], xi = u^2.

    Abbott and von Doenhoff: z_t = 5 t (0.2969 sqrt(xi) - 0.1260 xi - 0.3516 xi^2 + 0.2843 xi^3 + a4 xi^4),
    a4 = -0.1036 (closed TE) or -0.1015; mean line two parabolas joined at p; x = xi -+ z_t sin(theta),
    z = z_c +- z_t cos(theta).
    """
    d = designation.strip()
    sign = -1.0 if d.startswith("-") else 1.0
    d = d.lstrip("+-")
    m, p, t = sign * int(d[0]) / 100.0, int(d[1]) / 10.0, int(d[2:]) / 100.0
    u = np.asarray(u, dtype=float)
    xi = u * u
    a4 = -0.1036 if closed_te else -0.1015
    zt = 5 * t * (0.2969 * u - 0.1260 * xi - 0.3516 * xi**2 + 0.2843 * xi**3 + a4 * xi**4)
    if m == 0.0:
        zc, dzc = 0 * xi, 0 * xi
    else:
        fore = xi < p
        zc = np.where(fore, m / p**2 * (2 * p * xi - xi**2), m / (1 - p) ** 2 * (1 - 2 * p + 2 * p * xi - xi**2))
        dzc = np.where(fore, 2 * m / p**2 * (p - xi), 2 * m / (1 - p) ** 2 * (p - xi))
    th = np.arctan(dzc)
    s = 1.0 if side == "upper" else -1.0
    return xi - s * zt * np.sin(th), zc + s * zt * np.cos(th)


def naca4_closed_curve(designation: str, chord: float, n: int = 20001, closed_te: bool = True):
    """(x, z) polyline around the whole section, TE -> upper -> LE -> lower -> TE, m."""
    u = np.linspace(0.0, 1.0, n)
    xu, zu = naca4(designation, u, "upper", closed_te)
    xl, zl = naca4(designation, u, "lower", closed_te)
    return chord * np.concatenate([xu[::-1], xl[1:]]), chord * np.concatenate([zu[::-1], zl[1:]])


# ----------------------------------------------------------------------------------------------- Hermite
def hermite(r0, g0, r1, g1, a: float, x, derivative: int = 0):
    """(n, dim) points (or d/dx) of the cubic Hermite curve with r(0) = r0, r'(0) = g0, r(a) = r1,
    r'(a) = g1 at x in [0, a]."""
    s = np.atleast_1d(np.asarray(x, dtype=float)) / a
    if derivative == 0:
        H = [1 - 3 * s**2 + 2 * s**3, a * (s - 2 * s**2 + s**3), 3 * s**2 - 2 * s**3, a * (s**3 - s**2)]
    else:
        H = [(-6 * s + 6 * s**2) / a, 1 - 4 * s + 3 * s**2, (6 * s - 6 * s**2) / a, 3 * s**2 - 2 * s]
    return np.outer(H[0], r0) + np.outer(H[1], g0) + np.outer(H[2], r1) + np.outer(H[3], g1)


def hermite_polyline(r, g, lengths, per_element: int = 400):
    """(m, dim) points along a chain of Hermite curves through nodes r (k+1, dim), gradients g, element
    lengths (k,)."""
    pts = [hermite(r[i], g[i], r[i + 1], g[i + 1], lengths[i], np.linspace(0, lengths[i], per_element + 1)[:-1])
           for i in range(len(lengths))]
    pts.append(np.asarray(r[-1:], dtype=float))
    return np.concatenate(pts)


# ----------------------------------------------------------------------------------------------- sections
def thin_wall(curves) -> dict:
    """Properties per unit wall thickness of a thin-walled section made of polylines ``curves`` (a list
    of (x, z) pairs of arrays; straight segments, exact for them): perimeter P, centroid (xc, zc), second
    moments about the centroid Izz = int (x - xc)^2 ds, Ixx = int (z - zc)^2 ds, Ixz = int (x - xc)(z - zc) ds."""
    seg = []
    for x, z in curves:
        x, z = np.asarray(x, float), np.asarray(z, float)
        seg.append(np.stack([x[:-1], z[:-1], x[1:], z[1:]], 1))
    seg = np.concatenate(seg)
    dx, dz = seg[:, 2] - seg[:, 0], seg[:, 3] - seg[:, 1]
    ds = np.hypot(dx, dz)
    xm, zm = 0.5 * (seg[:, 0] + seg[:, 2]), 0.5 * (seg[:, 1] + seg[:, 3])
    P = ds.sum()
    xc, zc = (ds * xm).sum() / P, (ds * zm).sum() / P
    return {
        "P": P, "xc": xc, "zc": zc,
        "Izz": (ds * ((xm - xc) ** 2 + dx**2 / 12)).sum(),
        "Ixx": (ds * ((zm - zc) ** 2 + dz**2 / 12)).sum(),
        "Ixz": (ds * ((xm - xc) * (zm - zc) + dx * dz / 12)).sum(),
    }


def twist_similarity(eta, twist_deg: float):
    """(scale s, angle phi) with (1 - eta) + eta e^{i beta} = s e^{i phi}: the section of the ruled
    surface of Eqs 20, 24, 25 (no taper) at span fraction eta is the root section scaled by s about the
    LE and rotated by phi about the span axis."""
    z = (1 - np.asarray(eta, float)) + np.asarray(eta, float) * np.exp(1j * math.radians(twist_deg))
    return np.abs(z), np.angle(z)


def ruled_area(curve, dcurve, t_range, span: float, twist_deg: float, n_t: int = 4000, n_eta: int = 16) -> float:
    """Area of r(t, eta) = ((1 - eta) I + eta R_y(beta)) r0(t) + eta [0, span, 0] (Eqs 20, 24, 25, no
    taper), r0(t) = (x(t), 0, z(t)) = curve(t), dr0/dt = dcurve(t); composite Gauss-Legendre in t
    (n_t panels of 4 points) and Gauss-Legendre in eta (n_eta points)."""
    b = math.radians(twist_deg)
    R = np.array([[math.cos(b), 0, -math.sin(b)], [0, 1, 0], [math.sin(b), 0, math.cos(b)]])
    g4, w4 = np.polynomial.legendre.leggauss(4)
    edges = np.linspace(t_range[0], t_range[1], n_t + 1)
    h = np.diff(edges)
    t = (0.5 * (edges[:-1] + edges[1:])[:, None] + 0.5 * h[:, None] * g4[None, :]).reshape(-1)
    wt = (0.5 * h[:, None] * w4[None, :]).reshape(-1)
    ge, we = np.polynomial.legendre.leggauss(n_eta)
    eta, weta = 0.5 * (ge + 1), 0.5 * we
    xz, dxz = curve(t), dcurve(t)
    r0 = np.stack([xz[0], 0 * t, xz[1]], -1)
    d0 = np.stack([dxz[0], 0 * t, dxz[1]], -1)
    area = 0.0
    for e, w in zip(eta, weta):
        A = (1 - e) * np.eye(3) + e * R
        rt = d0 @ A.T
        re = r0 @ (R - np.eye(3)).T + np.array([0.0, span, 0.0])
        area += w * (wt * np.linalg.norm(np.cross(rt, re), axis=1)).sum()
    return float(area)


# ----------------------------------------------------------------------------------------------- beam
def twisted_beam(E: float, J0, m0: float, span: float, twist_deg: float, g: float = 9.81, n_el: int = 60,
                 n_modes: int = 4):
    """Euler-Bernoulli cantilever along y with bending in the x-z plane, for the ruled twisted blade.

    J0 (2, 2): [[Izz, Ixz], [Ixz, Ixx]] of the root section about its centroid in (x, z) (m^4, i.e.
    including the wall thickness); m0: mass per unit span at the root (kg/m). At span fraction eta the
    section is the root one scaled by s and rotated by phi (:func:`twist_similarity`): J = s^3 R J0 R^T,
    m = s m0 (thin wall, constant wall thickness). Energy 1/2 int E [u_x'', u_z''] J [u_x'', u_z'']^T dy.
    Cubic Hermite elements, 4-point Gauss, consistent mass; clamped at y = 0.

    Returns (tip displacement [u_x, u_z] of the axis under gravity -g e_z, bending frequencies (Hz) with
    their dominant direction 'x' (edgewise) or 'z' (flapwise), total mass).
    """
    import scipy.linalg as sla

    J0 = np.asarray(J0, float)
    le = span / n_el
    nn = n_el + 1
    ndof = 4 * nn  # per node: u_x, u_x', u_z, u_z'
    K = np.zeros((ndof, ndof))
    M = np.zeros((ndof, ndof))
    F = np.zeros(ndof)
    gp, gw = np.polynomial.legendre.leggauss(4)
    mass = 0.0
    for e in range(n_el):
        dofs = np.r_[4 * e: 4 * e + 8]
        ke, me, fe = np.zeros((8, 8)), np.zeros((8, 8)), np.zeros(8)
        for xg, wg in zip(gp, gw):
            s_ = 0.5 * (xg + 1)
            eta = (e + s_) / n_el
            sc, ph = twist_similarity(eta, twist_deg)
            c, sn = math.cos(ph), math.sin(ph)
            Rm = np.array([[c, -sn], [sn, c]])
            J = sc**3 * Rm @ J0 @ Rm.T
            m = sc * m0
            N = np.array([1 - 3 * s_**2 + 2 * s_**3, le * (s_ - 2 * s_**2 + s_**3), 3 * s_**2 - 2 * s_**3,
                          le * (s_**3 - s_**2)])
            B = np.array([-6 + 12 * s_, le * (-4 + 6 * s_), 6 - 12 * s_, le * (6 * s_ - 2)]) / le**2
            w = 0.5 * wg * le
            idx_x, idx_z = [0, 1, 4, 5], [2, 3, 6, 7]
            Bm = np.zeros((2, 8))
            Bm[0, idx_x], Bm[1, idx_z] = B, B
            Nm = np.zeros((2, 8))
            Nm[0, idx_x], Nm[1, idx_z] = N, N
            ke += w * E * Bm.T @ J @ Bm
            me += w * m * Nm.T @ Nm
            fe += w * m * (-g) * Nm[1]
            mass += w * m
        K[np.ix_(dofs, dofs)] += ke
        M[np.ix_(dofs, dofs)] += me
        F[dofs] += fe
    free = np.r_[4:ndof]
    Kf, Mf = K[np.ix_(free, free)], M[np.ix_(free, free)]
    u = np.linalg.solve(Kf, F[free])
    tip = np.array([u[-4], u[-2]])
    lam, phi = sla.eigh(Kf, Mf, subset_by_index=[0, n_modes - 1])
    freqs = np.sqrt(lam) / (2 * math.pi)
    dirs = ["x" if np.sum(ph[0::4] ** 2) > np.sum(ph[2::4] ** 2) else "z" for ph in phi.T]
    return tip, freqs, dirs, mass


# ----------------------------------------------------------------------------------------------- blade areas
def mesh_root_section(mesh):
    """[(r0, g0, r1, g1, a)] of the root elements' edges y = 0 of a blade mesh (its stored nodal r, r_x
    and chordwise element lengths, read as plain arrays): the model's section curve, to be integrated
    here independently of the package's shape functions."""
    parts = []
    for side in ("upper", "lower"):
        for e in mesh.info["element_grid"][side][0]:
            n0, n1 = mesh.elements[e][0], mesh.elements[e][1]
            parts.append((np.asarray(mesh.nodes[n0, 0:3]), np.asarray(mesh.nodes[n0, 3:6]),
                          np.asarray(mesh.nodes[n1, 0:3]), np.asarray(mesh.nodes[n1, 3:6]), float(mesh.size[e, 0])))
    return parts


def section_curves(parts, per_element: int = 400):
    """(x, z) polylines of the Hermite section curves ``parts`` (see :func:`mesh_root_section`)."""
    out = []
    for r0, g0, r1, g1, a in parts:
        p = hermite(r0, g0, r1, g1, a, np.linspace(0.0, a, per_element + 1))
        out.append((p[:, 0], p[:, 2]))
    return out


def hermite_ruled_area(parts, span: float, twist_deg: float, n_t: int = 200) -> float:
    """Area of the ruled twisted surface (Eqs 20, 24, 25, no taper) over the Hermite section curves."""
    area = 0.0
    for r0, g0, r1, g1, a in parts:
        def curve(t, r0=r0, g0=g0, r1=r1, g1=g1, a=a):
            p = hermite(r0, g0, r1, g1, a, t)
            return p[:, 0], p[:, 2]

        def dcurve(t, r0=r0, g0=g0, r1=r1, g1=g1, a=a):
            p = hermite(r0, g0, r1, g1, a, t, derivative=1)
            return p[:, 0], p[:, 2]

        area += ruled_area(curve, dcurve, (0.0, a), span, twist_deg, n_t=n_t)
    return area


def naca_ruled_area(designation: str, chord: float, span: float, twist_deg: float, n_t: int = 4000) -> float:
    """Area of the ruled twisted surface over the exact (closed-TE) NACA profile, both skins, in u
    (xi = u^2, smooth at the LE); d/du by central differences of step 1e-6."""
    area = 0.0
    for side in ("upper", "lower"):
        def curve(u, side=side):
            x, z = naca4(designation, u, side)
            return chord * x, chord * z

        def dcurve(u, side=side, h=1e-6):
            up, um = np.minimum(u + h, 1.0), np.maximum(u - h, 0.0)
            (xp, zp), (xm, zm) = naca4(designation, up, side), naca4(designation, um, side)
            return chord * (xp - xm) / (up - um), chord * (zp - zm) / (up - um)

        area += ruled_area(curve, dcurve, (0.0, 1.0), span, twist_deg, n_t=n_t)
    return area


def blade_beam(mesh, E: float, rho: float, t: float, span: float, twist_deg: float, g: float = 9.81,
               n_el: int = 60, n_modes: int = 4):
    """:func:`twisted_beam` of a blade mesh's root section: thin-wall integral of its Hermite section
    curves for E J and the mass per length rho t P."""
    p = thin_wall(section_curves(mesh_root_section(mesh)))
    J0 = t * np.array([[p["Izz"], p["Ixz"]], [p["Ixz"], p["Ixx"]]])
    return twisted_beam(E, J0, rho * t * p["P"], span, twist_deg, g=g, n_el=n_el, n_modes=n_modes)


def rotating_cantilever(lam: float, n_modes: int = 3, *, lag: bool = False, hub: float = 0.0,
                        n_basis: int = 16) -> np.ndarray:
    """Nondimensional frequencies omega / sqrt(EI / (rho A L^4)) of the rotating uniform Euler-Bernoulli
    cantilever, lam = Omega sqrt(rho A L^4 / EI), hub radius ``hub`` (in L), by Rayleigh-Ritz with
    integrated Legendre polynomials (w(0) = w'(0) = 0): EI w'''' - (T w')' = omega^2 rho A w with the
    centrifugal tension T = rho A Omega^2 (r0 (L - x) + (L^2 - x^2) / 2). Flapwise (out of the plane of
    rotation); ``lag``: in the plane, omega_lag^2 = omega_flap^2 - Omega^2 (the spin softening, exact for
    an inextensible beam). Converged to 1e-8 with 16 functions; it reproduces the published table
    (Wright et al. 1982; Hodges and Rutkowski 1981): 3.5160, 4.1373, 5.5850, 7.3604, 9.2568, 11.2023 at
    lam = 0, 2, ..., 10."""
    import scipy.linalg as sla
    from numpy.polynomial import Legendre

    x, w = np.polynomial.legendre.leggauss(80)
    x, w = 0.5 * (x + 1.0), 0.5 * w
    P, D1, D2 = [], [], []
    for k in range(n_basis):
        p2 = Legendre.basis(k, domain=[0, 1])
        P.append(p2.integ(2, lbnd=0)(x))
        D1.append(p2.integ(1, lbnd=0)(x))
        D2.append(p2(x))
    P, D1, D2 = (np.array(a).T for a in (P, D1, D2))
    T = lam**2 * (hub * (1.0 - x) + 0.5 * (1.0 - x * x))
    K = D2.T @ (w[:, None] * D2) + D1.T @ ((w * T)[:, None] * D1)
    M = P.T @ (w[:, None] * P)
    ev = sla.eigh(K, M, eigvals_only=True)[:n_modes]
    if lag:
        ev = ev - lam**2
    return np.sqrt(ev)


def donnell_panel(length: float, radius: float, angle: float, h: float, E: float, nu: float, rho: float,
                  count: int = 6, max_half_waves: int = 8):
    """The lowest ``count`` natural frequencies (Hz) of a circular cylindrical panel (axial length
    ``length``, arc ``radius * angle``) whose four edges are shear diaphragms, with their half-wave
    numbers: [(f, m, n), ...] ascending.

    Donnell-Mushtari equations (Leissa 1973, Eqs 2.3.1 and 2.3.4), x axial and s = R theta around,
    lambda = rho (1 - nu^2) omega^2 / E. With u = A cos(a x) sin(b s), v = B sin(a x) cos(b s),
    w = C sin(a x) sin(b s), a = m pi / length, b = n pi / (radius angle), they become the symmetric
    3 x 3 eigenproblem of the matrix in the code; the smallest root of each (m, n) is the transverse
    mode's (the two others are the in-plane modes, hundreds of times higher here).
    """
    k, out = h * h / 12.0, []
    for m in range(1, max_half_waves + 1):
        for n in range(1, max_half_waves + 1):
            a, b = m * math.pi / length, n * math.pi / (radius * angle)
            L = np.array([[a * a + (1 - nu) / 2 * b * b, (1 + nu) / 2 * a * b, -nu * a / radius],
                          [(1 + nu) / 2 * a * b, (1 - nu) / 2 * a * a + b * b, -b / radius],
                          [-nu * a / radius, -b / radius, 1 / radius**2 + k * (a * a + b * b) ** 2]])
            lam = float(np.linalg.eigvalsh(L)[0])
            out.append((math.sqrt(lam * E / (rho * (1 - nu * nu))) / (2 * math.pi), m, n))
    return sorted(out)[:count]
