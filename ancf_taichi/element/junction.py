"""Bonded junction: an energy term along an edge shared by two plates that meet at an angle, which keeps
the angle between their surfaces in large rotations (docs/theory.md, Sec. "Bonded junctions").

A junction element joins side ``sA`` of thin-plate element A to side ``sB`` of element B; their edges
coincide (the mesh ties r and the along-edge gradient of the edge nodes, geometry/constraints.py), the
cross-edge gradients stay free on each plate (the hinge of the ties alone). At the Gauss points of the
edge, with the unit normals nA = (rA_x x rA_y)/|.|, nB likewise and the unit edge tangent t (of A)::

    c = nA . nB,   s = (nA x nB) . t      (cos and sin of the angle theta from nA to nB about t)
    W = k / 2 [(c - C0)^2 + (s - S0)^2] = k (1 - cos(theta - theta0))      per unit reference edge length
    U = sum_g w_g |R_t| L_side W_g

C0, S0: the reference values. Only dot and triple products of current vectors enter: W is exactly zero,
with zero gradient, in the reference configuration and in every rigid rotation of it (frame-indifferent);
no velocity enters, so the mass matrix stays constant. k (N m / m per rad, i.e. N) is a rotational
spring per unit edge length, k = beta max(D/h) (``junction_stiffness``).

Junction element coordinates: the 12 nodal vectors of A, then the 12 of B (72 full coordinates)::

    vector k  = 0 .. 11: A's nodal vector k (node k // 3, v = k % 3: r, r_x, r_y), 12 .. 23: B's
    dofs[j, k] = 9 * node + 3 * v        (full index of the vector's x component)

Kernels: module-level, all data ndarray arguments (compiled once per process for every mesh)::

    q    (n_dofs,)            full coordinates
    dofs (n_j, 24) i32        base full index of each nodal vector
    tab  (n_j, n_g, 24, 2)    d N_k / dx, d N_k / dy of the owning element at the edge point (physical)
    tsel (n_j, 2)             t = tsel0 rA_x + tsel1 rA_y  (the along-edge gradient of A)
    ref  (n_j, n_g, 3)        C0, S0, w_g |R_t| L_side
    kj   (n_j,)               k of each junction element, N
"""
# no "from __future__ import annotations": Taichi reads the kernel argument annotations as types

import logging

import numpy as np
import taichi as ti

from ..runtime import prepare_front_end

prepare_front_end()  # before the decorators below: they run Taichi's class-body test at import

from ..errors import InputError, check_choice, check_int, check_positive
from ..launch import BoundLaunch, load_into
from .perturbed_copies import PerturbedCopies
from .quadrature import SIDES, gauss_1d
from .shape import shape_functions

log = logging.getLogger(__name__)
SERIAL_BELOW = 32  # junction elements: fewer run their kernels on one thread (like thin_plate's compact variant)
# ... and take their tangent from the force kernel on perturbed copies (element/perturbed_copies.py): the
# tangent kernel's first call in a process (0.1 s) is never paid
COPIES_TANGENT_BELOW = SERIAL_BELOW
TANGENTS = ("kernel", "copies")

N_VEC = 24  # nodal vectors per junction element (12 of each plate)
N_COORD = 72
SIDE_NAMES = ("x_min", "x_max", "y_min", "y_max")  # side codes 0 .. 3 in mesh.junctions
DEFAULT_BETA = 1.0e2  # k = beta max(D / h): docs/theory.md, "Choosing k"
GAP_TOLERANCE = 1e-8  # relative to the edge length: the two sides must coincide in the reference


# -- set-up (numpy) --------------------------------------------------------------------------------------
def _side_points(side: int, s: np.ndarray, a: float, b: float):
    """Local (x, y) of the edge parameter s in [0, 1] on a side, and the along-edge derivative order."""
    fixed, value = SIDES[SIDE_NAMES[side]]
    if fixed == 0:  # x = 0 or a: the side runs along y
        return np.full_like(s, value * a), s * b, (0.0, 1.0), b
    return s * a, np.full_like(s, value * b), (1.0, 0.0), a


def edge_rule_1d(rule: str, n: int):
    """Points s in [0, 1] and weights (sum 1) along a junction edge: ``"nodal"`` (the 2-point Lobatto
    rule, s = 0, 1: the energy at the edge nodes, from their own nodal gradients) or ``"gauss"`` (n-point
    Gauss-Legendre)."""
    if rule == "nodal":
        return np.array([0.0, 1.0]), np.array([0.5, 0.5])
    if rule == "gauss":
        return gauss_1d(n)
    raise InputError(f"junction rule = {rule!r} is not one of ['nodal', 'gauss']")


def junction_geometry(mesh, junctions, gauss: int = 4, rule: str = "nodal") -> dict:
    """Tables of the junction kernels from the mesh's reference coordinates (numpy, set-up only).

    Parameters
    ----------
    mesh : Mesh
    junctions : (n_j, 4) int
        (element A, side of A, element B, side of B), sides coded as in SIDE_NAMES.
    gauss : int
        Gauss points along each edge (the integrand is smooth; 4 integrates it to round-off for the
        cubic edges here).

    Returns
    -------
    dict with ``dofs`` (n_j, 24) int32, ``tab`` (n_j, n_g, 24, 2), ``tsel`` (n_j, 2), ``ref``
    (n_j, n_g, 3), ``cross_size`` (n_j, 2) the two elements' sizes across the edge (m), ``angle_deg``
    (n_j, n_g) the reference angle theta0 between the normals, degrees.
    """
    gauss = check_int("junction gauss", gauss, 1, 20)
    J = np.asarray(junctions, dtype=np.int64).reshape(-1, 4)
    nj = J.shape[0]
    s, w = edge_rule_1d(rule, gauss)
    gauss = s.size
    dofs = np.zeros((nj, N_VEC), dtype=np.int32)
    tab = np.zeros((nj, gauss, N_VEC, 2))
    tsel = np.zeros((nj, 2))
    ref = np.zeros((nj, gauss, 3))
    cross = np.zeros((nj, 2))
    angle = np.zeros((nj, gauss))
    ecoord = mesh.element_coordinates().reshape(mesh.n_elements, 12, 3)
    for j, (ea, sa, eb, sb) in enumerate(J):
        if not (0 <= sa < 4 and 0 <= sb < 4):
            raise InputError(f"junction {j}: sides ({sa}, {sb}) not in 0 .. 3 ({list(SIDE_NAMES)})")
        aA, bA = mesh.size[ea]
        aB, bB = mesh.size[eb]
        xA, yA, tA, LA = _side_points(int(sa), s, aA, bA)
        # B's parameter: the same direction as A's, or reversed (compare the end points)
        ends_A = shape_functions(*_side_points(int(sa), np.array([0.0, 1.0]), aA, bA)[:2], aA, bA) @ ecoord[ea]
        ends_B = shape_functions(*_side_points(int(sb), np.array([0.0, 1.0]), aB, bB)[:2], aB, bB) @ ecoord[eb]
        scale = max(LA, 1e-300)
        same = np.abs(ends_A - ends_B).max()
        rev = np.abs(ends_A - ends_B[::-1]).max()
        if min(same, rev) > GAP_TOLERANCE * scale:
            raise InputError(
                f"junction {j}: side {SIDE_NAMES[sa]} of element {ea} and side {SIDE_NAMES[sb]} of element "
                f"{eb} do not coincide in the reference configuration (gap {min(same, rev):.3g} m)"
            )
        sB = s if same <= rev else 1.0 - s
        xB, yB, _, _ = _side_points(int(sb), sB, aB, bB)
        for col, (x, y, a, b, e) in enumerate(((xA, yA, aA, bA, ea), (xB, yB, aB, bB, eb))):
            tab[j, :, 12 * col:12 * col + 12, 0] = shape_functions(x, y, a, b, 1, 0)
            tab[j, :, 12 * col:12 * col + 12, 1] = shape_functions(x, y, a, b, 0, 1)
            nodes = mesh.elements[e]
            dofs[j, 12 * col:12 * col + 12] = (9 * np.repeat(nodes, 3) + 3 * np.tile(np.arange(3), 4))
        tsel[j] = tA
        cross[j] = (aA if tA[1] else bA, aB if SIDES[SIDE_NAMES[sb]][0] == 0 else bB)
        # reference values
        qA, qB = ecoord[ea], ecoord[eb]
        ax, ay = tab[j, :, :12, 0] @ qA, tab[j, :, :12, 1] @ qA
        bx, by = tab[j, :, 12:, 0] @ qB, tab[j, :, 12:, 1] @ qB
        nA, nB = np.cross(ax, ay), np.cross(bx, by)
        nA /= np.linalg.norm(nA, axis=1, keepdims=True)
        nB /= np.linalg.norm(nB, axis=1, keepdims=True)
        t = tA[0] * ax + tA[1] * ay
        tn = np.linalg.norm(t, axis=1)
        th = t / tn[:, None]
        c0 = np.einsum("gc,gc->g", nA, nB)
        s0 = np.einsum("gc,gc->g", np.cross(nA, nB), th)
        ref[j, :, 0], ref[j, :, 1], ref[j, :, 2] = c0, s0, w * tn * LA
        angle[j] = np.degrees(np.arctan2(s0, c0))
    return {"dofs": dofs, "tab": tab, "tsel": tsel, "ref": ref, "cross_size": cross, "angle_deg": angle}


def bending_stiffness(E: float, nu: float, thickness: float) -> float:
    """D = E t^3 / (12 (1 - nu^2)), N m."""
    return E * thickness**3 / (12.0 * (1.0 - nu * nu))


def junction_stiffness(D_A, D_B, h_A, h_B, beta: float = DEFAULT_BETA) -> np.ndarray:
    """k = beta max(D_A / h_A, D_B / h_B) per junction element (N): the joint's rotational compliance
    1/k is 1/beta of the cross-edge bending compliance h/D of the more flexible neighbouring element."""
    beta = check_positive("geometry.junction_beta", beta)
    return beta * np.maximum(np.asarray(D_A, float) / np.asarray(h_A, float),
                             np.asarray(D_B, float) / np.asarray(h_B, float))


# -- kernels -----------------------------------------------------------------------------------------------
@ti.func
def _vec(q: ti.template(), d):
    return ti.Vector([q[d], q[d + 1], q[d + 2]])


@ti.func
def _interpolants(q: ti.template(), dofs: ti.template(), tab: ti.template(), j, g):
    """rA_x, rA_y, rB_x, rB_y at edge point g of junction j."""
    ax = ti.Vector([0.0, 0.0, 0.0])
    ay = ti.Vector([0.0, 0.0, 0.0])
    bx = ti.Vector([0.0, 0.0, 0.0])
    by = ti.Vector([0.0, 0.0, 0.0])
    for k in range(12):
        qa = _vec(q, dofs[j, k])
        qb = _vec(q, dofs[j, 12 + k])
        ax += tab[j, g, k, 0] * qa
        ay += tab[j, g, k, 1] * qa
        bx += tab[j, g, 12 + k, 0] * qb
        by += tab[j, g, 12 + k, 1] * qb
    return ax, ay, bx, by


@ti.func
def _point(ax, ay, bx, by, t0, t1, c0, s0, wk):
    """(dW/drA_x, dW/drA_y, dW/drB_x, dW/drB_y, W) at one edge point; wk = w |R_t| L k."""
    na = ax.cross(ay)
    nb = bx.cross(by)
    la = na.norm()
    lb = nb.norm()
    ha = na / la
    hb = nb / lb
    t = t0 * ax + t1 * ay
    lt = t.norm()
    ht = t / lt
    m = ha.cross(hb)
    dc = ha.dot(hb) - c0
    ds = m.dot(ht) - s0
    W = 0.5 * wk * (dc * dc + ds * ds)
    ga = wk * (dc * hb + ds * hb.cross(ht))  # dW / d nA_hat
    gb = wk * (dc * ha + ds * ht.cross(ha))  # dW / d nB_hat
    gt = (wk * ds) * m  # dW / d t_hat
    va = (ga - ga.dot(ha) * ha) / la  # dW / d nA (unnormalised)
    vb = (gb - gb.dot(hb) * hb) / lb
    vt = (gt - gt.dot(ht) * ht) / lt
    Pax = ay.cross(va) + t0 * vt
    Pay = va.cross(ax) + t1 * vt
    Pbx = by.cross(vb)
    Pby = vb.cross(bx)
    return Pax, Pay, Pbx, Pby, W


@ti.kernel
def junction_force_kernel(q: ti.types.ndarray(), dofs: ti.types.ndarray(), tab: ti.types.ndarray(),
                          tsel: ti.types.ndarray(), ref: ti.types.ndarray(), kj: ti.types.ndarray(),
                          fe: ti.types.ndarray(), We: ti.types.ndarray(), serial: ti.template()):
    """Element gradients fe (n_j, 72) = dU_j/dq_j and energies We (n_j,); ``serial``: on one thread."""
    ti.loop_config(serialize=serial)
    for j in range(dofs.shape[0]):
        for i in range(N_COORD):
            fe[j, i] = 0.0
        Wj = 0.0
        for g in range(tab.shape[1]):
            ax, ay, bx, by = _interpolants(q, dofs, tab, j, g)
            Pax, Pay, Pbx, Pby, W = _point(ax, ay, bx, by, tsel[j, 0], tsel[j, 1], ref[j, g, 0],
                                           ref[j, g, 1], ref[j, g, 2] * kj[j])
            Wj += W
            for k in range(12):
                fa = tab[j, g, k, 0] * Pax + tab[j, g, k, 1] * Pay
                fb = tab[j, g, 12 + k, 0] * Pbx + tab[j, g, 12 + k, 1] * Pby
                for c in ti.static(range(3)):
                    fe[j, 3 * k + c] += fa[c]
                    fe[j, 36 + 3 * k + c] += fb[c]
        We[j] = Wj


@ti.kernel
def junction_tangent_kernel(q: ti.types.ndarray(), dofs: ti.types.ndarray(), tab: ti.types.ndarray(),
                            tsel: ti.types.ndarray(), ref: ti.types.ndarray(), kj: ti.types.ndarray(),
                            hpos: ti.types.ndarray(), rel: float, Ke: ti.types.ndarray(), serial: ti.template()):
    """Element tangents Ke (n_j, 72, 72) by central differences of the element gradient.

    One thread per (junction, column jc = 3 k + c): the perturbation of coordinate c of nodal vector k by
    +-h moves rA_x, rA_y (k < 12) or rB_x, rB_y (k >= 12) by h dN_k/dx e_c, h dN_k/dy e_c. Step
    h = rel hpos[j] for a position coordinate, rel for a gradient one. Each thread owns its column.
    """
    ti.loop_config(serialize=serial)
    for j, jc in ti.ndrange(dofs.shape[0], N_COORD):
        k = jc // 3
        cc = jc % 3
        ec = ti.Vector([0.0, 0.0, 0.0])
        for c in ti.static(range(3)):
            if cc == c:
                ec[c] = 1.0
        h = rel
        if (dofs[j, k] % 9) < 3:
            h = rel * hpos[j]
        onA = ti.select(k < 12, 1.0, 0.0)
        for i in range(N_COORD):
            Ke[j, i, jc] = 0.0
        inv = 0.5 / h
        for g in range(tab.shape[1]):
            ax0, ay0, bx0, by0 = _interpolants(q, dofs, tab, j, g)
            dx = tab[j, g, k, 0] * ec
            dy = tab[j, g, k, 1] * ec
            for side in range(2):
                sg = 1.0 - 2.0 * side
                ax = ax0 + (sg * h * onA) * dx
                ay = ay0 + (sg * h * onA) * dy
                bx = bx0 + (sg * h * (1.0 - onA)) * dx
                by = by0 + (sg * h * (1.0 - onA)) * dy
                Pax, Pay, Pbx, Pby, W = _point(ax, ay, bx, by, tsel[j, 0], tsel[j, 1], ref[j, g, 0],
                                               ref[j, g, 1], ref[j, g, 2] * kj[j])
                for r in range(12):
                    fa = tab[j, g, r, 0] * Pax + tab[j, g, r, 1] * Pay
                    fb = tab[j, g, 12 + r, 0] * Pbx + tab[j, g, 12 + r, 1] * Pby
                    for c in ti.static(range(3)):
                        Ke[j, 3 * r + c, jc] += (sg * inv) * fa[c]
                        Ke[j, 36 + 3 * r + c, jc] += (sg * inv) * fb[c]


# -- the energy term ---------------------------------------------------------------------------------------
class BondedJunctions:
    """The bonded-junction energy term of a mesh (``model.add_energy_term``, KERNEL_CONTRACT item 3).

    Parameters
    ----------
    mesh : Mesh
    junctions : (n_j, 4) int
        (element A, side A, element B, side B); default ``mesh.junctions``.
    stiffness : (n_j,) float or float
        k per junction element, N (rotational spring per unit edge length, N m / m / rad).
    gauss : int
        Gauss points along each edge.
    tangent : "kernel" or "copies", optional
        The element tangents by the tangent kernel or by the force kernel on perturbed copies of the
        junction elements (element/perturbed_copies.py); default: copies below ``COPIES_TANGENT_BELOW``
        junction elements.

    Attributes
    ----------
    element_dofs : (n_j, 72) int     full coordinates of each junction element (A's 36, then B's)
    k : (n_j,) float                 the spring stiffness, N
    geometry : dict                  the tables of ``junction_geometry``
    """

    def __init__(self, mesh, junctions=None, stiffness=None, gauss: int = 4, rule: str = "nodal",
                 tangent: str | None = None):
        J = np.asarray(mesh.junctions if junctions is None else junctions, dtype=np.int64).reshape(-1, 4)
        if J.shape[0] == 0:
            raise InputError("a bonded-junction term needs at least one junction edge; the mesh has none")
        self.n_dofs = mesh.n_dofs
        self.junctions = J
        self.geometry = geo = junction_geometry(mesh, J, gauss, rule)
        self.n_elem = J.shape[0]
        if tangent is None:
            tangent = "copies" if self.n_elem < COPIES_TANGENT_BELOW else "kernel"
        self.tangent = check_choice("tangent", tangent, TANGENTS)
        self._copies = None  # (PerturbedCopies, its force launch, its q, fe and k), on the first tangent
        self.dofs = np.ascontiguousarray(geo["dofs"], dtype=np.int32)
        base = geo["dofs"].astype(np.int64)
        self.element_dofs = (base[:, :, None] + np.arange(3)[None, None, :]).reshape(self.n_elem, N_COORD)
        self.tab = np.ascontiguousarray(geo["tab"])
        self.tsel = np.ascontiguousarray(geo["tsel"])
        self.ref = np.ascontiguousarray(geo["ref"])
        self.hpos = np.ascontiguousarray(np.sqrt(mesh.size[J[:, 0], 0] * mesh.size[J[:, 0], 1]))
        self.k = np.zeros(self.n_elem)
        self.set_stiffness(1.0 if stiffness is None else stiffness)
        self._energy_q = None
        self._energy = 0.0
        # launch buffers, updated in place: the launches are bound once (ancf_taichi/launch.py)
        self._q = np.zeros(self.n_dofs)
        self._fe = np.zeros((self.n_elem, N_COORD))
        self._We = np.zeros(self.n_elem)
        self._Ke = None
        # a few junction elements (small models) run on one thread: no worker thread to wake per launch
        self.serial = self.n_elem < SERIAL_BELOW
        self._force_launch = BoundLaunch(junction_force_kernel, self._q, self.dofs, self.tab, self.tsel,
                                         self.ref, self.k, self._fe, self._We, self.serial)
        self._tangent_launch = None

    def set_stiffness(self, stiffness) -> None:
        """k per junction element (scalar or (n_j,)), N; no recompilation."""
        k = np.broadcast_to(np.asarray(stiffness, dtype=np.float64), (self.n_elem,)).copy()
        if np.any(~np.isfinite(k)) or np.any(k < 0.0):
            raise InputError(f"junction stiffness must be finite and >= 0, got min {k.min():g}")
        np.copyto(self.k, k)  # in place: the bound launches hold its address
        if self._copies is not None:  # the batch's k, bound in its launch
            copies, _, _, _, kb = self._copies
            np.copyto(kb, copies.repeat(self.k))
        self._energy_q = None

    def element_forces(self, q_full: np.ndarray):
        """((n_j, 72) element gradients, (n_j,) element energies) at the full coordinates."""
        load_into(self._q, q_full)
        self._force_launch()
        return self._fe.copy(), self._We.copy()

    def gradient(self, q_full: np.ndarray) -> np.ndarray:
        """(n_dofs,) dU_junction/dq_full (assembled in element order: reproducible)."""
        load_into(self._q, q_full)
        self._force_launch()
        self._energy_q = np.array(q_full, dtype=np.float64)
        self._energy = float(self._We.sum())
        return np.bincount(self.element_dofs.reshape(-1), weights=self._fe.reshape(-1), minlength=self.n_dofs)

    def strain_energy(self, q_full: np.ndarray) -> float:
        """U_junction (J)."""
        q_full = np.asarray(q_full, dtype=np.float64)
        if self._energy_q is not None and np.array_equal(q_full, self._energy_q):
            return self._energy
        return float(self.element_forces(q_full)[1].sum())

    def element_tangents(self, q_full: np.ndarray, rel_step: float | None = None) -> np.ndarray:
        """(n_j, 72, 72) d2U_j/dq_j^2 by central differences of the element gradient (not symmetrised)."""
        rel = float(np.finfo(np.float64).eps ** (1.0 / 3.0)) if rel_step is None else float(rel_step)
        if self.tangent == "copies":
            return self._copies_tangent(q_full, rel)
        load_into(self._q, q_full)
        if self._tangent_launch is None:
            self._Ke = np.zeros((self.n_elem, N_COORD, N_COORD))
            self._tangent_launch = BoundLaunch(junction_tangent_kernel, self._q, self.dofs, self.tab,
                                               self.tsel, self.ref, self.k, self.hpos, rel, self._Ke,
                                               self.serial)
        self._tangent_launch.set_scalar("rel", rel)
        self._tangent_launch()
        return self._Ke.copy()

    def _copies_tangent(self, q_full, rel: float) -> np.ndarray:
        """Central differences of the force kernel on 144 perturbed copies of each junction element (the
        tangent kernel's steps: rel * hpos for a position coordinate, rel for a gradient one)."""
        if self._copies is None:
            scale = np.where(self.element_dofs % 9 < 3, self.hpos[:, None], 1.0)
            copies = PerturbedCopies(self.element_dofs, scale, "central")
            nb = copies.n_batch
            qb = np.zeros(nb * N_COORD)
            fe = np.zeros((nb, N_COORD))
            kb = copies.repeat(self.k)
            dofs = np.ascontiguousarray(N_COORD * np.arange(nb)[:, None] + 3 * np.arange(N_VEC), dtype=np.int32)
            launch = BoundLaunch(junction_force_kernel, qb, dofs, copies.repeat(self.tab), copies.repeat(self.tsel),
                                 copies.repeat(self.ref), kb, fe, np.zeros(nb), self.serial)
            self._copies = (copies, launch, qb, fe, kb)
        copies, launch, qb, fe, _ = self._copies
        np.copyto(qb, copies.coordinates(q_full, rel).reshape(-1))
        launch()
        return copies.hessians(fe)

    def angles_deg(self, q_full: np.ndarray) -> np.ndarray:
        """(n_j, n_g) current angle between the normals at the edge points, degrees (numpy; post-processing)."""
        q = np.asarray(q_full, dtype=float)
        out = np.zeros(self.ref.shape[:2])
        for j in range(self.n_elem):
            qe = np.stack([q[d:d + 3] for d in self.dofs[j]])  # (24, 3)
            ax, ay = self.tab[j, :, :12, 0] @ qe[:12], self.tab[j, :, :12, 1] @ qe[:12]
            bx, by = self.tab[j, :, 12:, 0] @ qe[12:], self.tab[j, :, 12:, 1] @ qe[12:]
            nA, nB = np.cross(ax, ay), np.cross(bx, by)
            nA /= np.linalg.norm(nA, axis=1, keepdims=True)
            nB /= np.linalg.norm(nB, axis=1, keepdims=True)
            t = self.tsel[j, 0] * ax + self.tsel[j, 1] * ay
            t /= np.linalg.norm(t, axis=1, keepdims=True)
            out[j] = np.degrees(np.arctan2(np.einsum("gc,gc->g", np.cross(nA, nB), t),
                                           np.einsum("gc,gc->g", nA, nB)))
        return out


JUNCTION_KINDS = ("bonded", "hinged")


def section_bending_stiffness(section) -> np.ndarray:
    """(n_elem,) D of each plate element for k: the larger of D_11, D_22 of its ShellSection (N m;
    E t^3 / (12 (1 - nu^2)) for an isotropic plate)."""
    D = np.asarray(section.D, dtype=float)
    return np.maximum(D[:, 0, 0], D[:, 1, 1])


def section_junction_stiffness(term: "BondedJunctions", section) -> np.ndarray:
    """k = beta max(D_A / h_A, D_B / h_B) of each junction element of ``term`` (``junction_stiffness``)."""
    D = section_bending_stiffness(section)
    h = term.geometry["cross_size"]
    J = term.junctions
    return junction_stiffness(D[J[:, 0]], D[J[:, 2]], h[:, 0], h[:, 1], term.beta)


def bonded_junction_term(mesh, section, beta: float | None = None, gauss: int = 4,
                         rule: str = "nodal") -> BondedJunctions:
    """The bonded junctions of ``mesh.junctions`` with k = beta D / h (``junction_stiffness``): D of the
    two plate elements' sections (``section_bending_stiffness``; a ShellSection, or a MaterialConfig for
    an isotropic plate), h their sizes across the edge."""
    from .constitutive import ShellSection

    term = BondedJunctions(mesh, gauss=gauss, rule=rule)
    term.beta = float(DEFAULT_BETA if beta is None else check_positive("geometry.junction_beta", beta))
    if not isinstance(section, ShellSection):
        from .constitutive import section_of_material

        section = section_of_material(mesh.n_elements, section)
    term.set_stiffness(section_junction_stiffness(term, section))
    return term
