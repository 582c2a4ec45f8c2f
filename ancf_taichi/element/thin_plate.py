"""Taichi kernels of the ANCF thin-plate element: elastic forces, strain energy, finite-difference tangent
(paper Sec. 5.2, Eqs 31-35; the formulation and its deviations from the paper are in docs/theory.md).

Element (paper Sec. 3.1, Eqs 14-15), 4 nodes of 9 coordinates, 36 in all::

    y
    ^
    3 (0,b) ------- 2 (a,b)        element coordinate c = 9 * node + 3 * v + i
    |                 |            v = 0: r, 1: r_x, 2: r_y;  i = 0, 1, 2: the vector's component
    0 (0,0) ------- 1 (a,0)  --> x  nodal vector k = 3 * node + v  (k = 0 .. 11), r = sum_k N_k q_k

Energy per unit reference area (Koiter / Kirchhoff-Love, relative to the initially curved, stress-free
reference configuration R(x, y)), with the section's A, B, D (element/constitutive.py)::

    eps_ab   = (r_a . r_b - R_a . R_b) / 2            Green-Lagrange membrane strain (covariant)
    kappa_ab = nhat . r_ab - Nhat . R_ab              change of the second fundamental form, nhat = n/|n|
    e = T [eps_xx, eps_yy, 2 eps_xy],  k = T [kappa_xx, kappa_yy, 2 kappa_xy]   local orthonormal frame
    W = 1/2 [e; k]^T S [e; k],   S = [[A, -B], [-B, D]],   U = sum_gp w sqrt(det A) a b W

The membrane strain is evaluated in the displacement form eps_ab = (R_a.u_b + u_a.R_b + u_a.u_b)/2 with
u = q - q0, so that it is exactly zero in the reference configuration and free of the cancellation of
r_a . r_b - R_a . R_b; the finite-difference tangent then resolves the small bending stiffness next to
the large membrane one.

Compiled once per process, whatever the mesh or the material: the kernels are module-level functions
whose arguments are all ndarrays (connectivity, reference tables, per-Gauss-point reference data and
section stiffness, the coordinates and the outputs), so Taichi's offline cache serves every model and
every later process (docs/performance.md, "Compile once"). The one compile-time argument is the number
of Gauss points (a run-time trip count let LLVM vectorise the point loop, 2.7x slower). The loops over
the 12 nodal vectors are unrolled (static loops of scalar code: the element's 36-vectors stay in
registers; the same products as Taichi matrix operations compiled 3x longer); the Gauss-point and
element loops are run-time loops.

Assembly (``assembly``): by default race-free - each element writes its 36-vector, then each node sums
the rows of its elements in a fixed order - so forces are bit-for-bit reproducible; atomic adds are the
alternative (same speed within 10 %, last bits vary with the thread schedule).
"""
# no "from __future__ import annotations": Taichi reads the kernel argument annotations as types

import logging
import time

import numpy as np
import taichi as ti

from ..runtime import prepare_front_end

prepare_front_end()  # before the decorators below: they run Taichi's class-body test at import

from ..errors import InputError, check_choice, check_int
from ..launch import BoundLaunch, bound_launch_available, load_into
from .constitutive import ShellSection, covariant_stiffness, section_of_material
from .perturbed_copies import PerturbedCopies
from .quadrature import element_tables, shape_tables

log = logging.getLogger(__name__)

N_COORD = 36  # coordinates per element
N_VEC = 12  # nodal vectors per element
N_GEO = 10  # per-Gauss-point reference data: R_x (3), R_y (3), B_xx, B_yy, B_xy, w sqrt(det A) a b
# Meshes with fewer elements use the compact kernels (run-time loops over the nodal vectors): slower per
# element, but a fraction of the unrolled kernels' per-process front end and code generation, which is
# what a small model's run costs (docs/performance.md, "Small models")
UNROLL_MIN_ELEMENTS = 32
# Meshes with fewer elements take their tangent from the force kernel on perturbed copies of the elements
# (element/perturbed_copies.py): the tangent kernel's first call in a process (0.15 s) is never paid
COPIES_TANGENT_BELOW = UNROLL_MIN_ELEMENTS
TANGENTS = ("kernel", "copies")

_nd_1 = ti.types.ndarray(ndim=1)  # q, q0, force (n_dofs,); We (n_elem,)
_nd_2 = ti.types.ndarray(ndim=2)  # size (n_elem, 2); fe, fbase (n_elem, 36)
_nd_3 = ti.types.ndarray(ndim=3)  # Ke (n_elem, 36, 36)
_nd_conn = ti.types.ndarray(dtype=ti.i32, ndim=2)  # (n_elem, 4)
_nd_i32 = ti.types.ndarray(dtype=ti.i32, ndim=1)  # node_ptr, node_slot
_nd_tab = ti.types.ndarray(dtype=ti.types.vector(5, float), ndim=2)  # (n_gp, 12) normalised N_xi .. N_xieta
_nd_geo = ti.types.ndarray(dtype=ti.types.vector(N_GEO, float), ndim=2)  # (n_elem, n_gp)
_nd_stiff = ti.types.ndarray(dtype=ti.types.vector(21, float), ndim=2)  # (n_elem, n_gp) packed S_cov
# index of entry (i, j) of a symmetric 6 x 6 matrix in its packed 21-vector (upper triangle, row by row)
_SYM = [[0] * 6 for _ in range(6)]
_I, _J = np.triu_indices(6)
for _n, (_i, _j) in enumerate(zip(_I, _J)):
    _SYM[_i][_j] = _SYM[_j][_i] = _n
_nd_interp = ti.types.ndarray(dtype=ti.types.vector(15, float), ndim=2)  # (n_elem, n_gp)


def reference_geometry(mesh, gauss: int) -> dict:
    """Reference-surface data at the gauss x gauss points of every element (numpy, set-up only).

    Returns a dict of arrays::

        R      (n_elem, n_gp, 2, 3)  R_x, R_y
        Acov   (n_elem, n_gp, 3)     A_xx, A_yy, A_xy           (first fundamental form)
        Acon   (n_elem, n_gp, 3)     A^xx, A^yy, A^xy           (its inverse)
        Bref   (n_elem, n_gp, 3)     B_xx, B_yy, B_xy           (second fundamental form, unit normal)
        wdet   (n_elem, n_gp)        w_g sqrt(det A) a b        (integration weight per unit dxi deta)
    """
    tables, _, _, w = shape_tables(gauss)
    e0 = mesh.element_coordinates().reshape(mesh.n_elements, N_VEC, 3)
    N = element_tables(tables, mesh.size)  # (6, n_elem, n_gp, 12), derivatives in x, y
    d = np.einsum("deGk,ekc->deGc", N, e0)  # (6, n_elem, n_gp, 3): r, r_x, r_y, r_xx, r_yy, r_xy
    rx, ry, rxx, ryy, rxy = d[1], d[2], d[3], d[4], d[5]
    axx = np.einsum("egc,egc->eg", rx, rx)
    ayy = np.einsum("egc,egc->eg", ry, ry)
    axy = np.einsum("egc,egc->eg", rx, ry)
    det = axx * ayy - axy**2
    if np.any(det <= 0.0) or not np.all(np.isfinite(det)):
        bad = int(np.argwhere(~(det > 0.0))[0, 0])
        raise InputError(
            f"element {bad} has a degenerate reference surface (r_x parallel to r_y or zero) at a Gauss "
            "point; check the mesh's nodal gradients"
        )
    n = np.cross(rx, ry)
    nhat = n / np.linalg.norm(n, axis=-1, keepdims=True)
    bxx = np.einsum("egc,egc->eg", nhat, rxx)
    byy = np.einsum("egc,egc->eg", nhat, ryy)
    bxy = np.einsum("egc,egc->eg", nhat, rxy)
    ab = mesh.size[:, 0] * mesh.size[:, 1]
    return {
        "R": np.stack([rx, ry], axis=2),
        "Acov": np.stack([axx, ayy, axy], axis=-1),
        "Acon": np.stack([ayy / det, axx / det, -axy / det], axis=-1),
        "Bref": np.stack([bxx, byy, bxy], axis=-1),
        "wdet": w[None, :] * np.sqrt(det) * ab[:, None],
    }


# -- Taichi functions ----------------------------------------------------------------------------------
# Every per-mesh array is an argument (ti.template() in the functions, ndarray in the kernels), so the
# compiled kernels serve any mesh. The loops over the 12 nodal vectors are unrolled, so that the element's
# 36-vectors live in registers instead of on the stack (the force kernel: 2-3x faster for a few seconds
# of compile, docs/performance.md); ``unroll = False`` (the compact variant of small meshes, and the
# tangent's first phase, which runs once per tangent) keeps run-time loops, except the force's
# interpolation sums at each Gauss point, unrolled in both variants. The Gauss-point loop is never
# unrolled.
@ti.func
def _gscale(k, a, b):
    """Factor [1, a, b] of nodal vector k (value, r_x, r_y)."""
    s = 1.0
    v = k % 3
    if v == 1:
        s = a
    elif v == 2:
        s = b
    return s


@ti.func
def _gather(q: ti.template(), q0: ti.template(), conn: ti.template(), e, a, b, unroll: ti.template()):
    """The element's coordinates q_e and displacements u_e = q_e - q0_e (36-vectors, read once per
    element), each nodal vector pre-multiplied by its gradient factor [1, a, b], so that the Gauss-point
    sums read the normalised tables directly."""
    qe = ti.Vector.zero(float, N_COORD)
    ue = ti.Vector.zero(float, N_COORD)
    if ti.static(unroll):
        for k in ti.static(range(N_VEC)):
            _gather_k(q, q0, conn, e, k, a, b, qe, ue)
    else:
        for k in range(N_VEC):
            _gather_k(q, q0, conn, e, k, a, b, qe, ue)
    return qe, ue


@ti.func
def _gather_k(q: ti.template(), q0: ti.template(), conn: ti.template(), e, k, a, b, qe: ti.template(),
              ue: ti.template()):
    d = 9 * conn[e, k // 3] + 3 * (k % 3)
    s = _gscale(k, a, b)
    for c in ti.static(range(3)):
        qe[3 * k + c] = s * q[d + c]
        ue[3 * k + c] = s * (q[d + c] - q0[d + c])


@ti.func
def _interpolate(tab: ti.template(), g, qe, ue, ia, ib, unroll: ti.template()):
    """u_x, u_y, r_xx, r_yy, r_xy at Gauss point g from the scaled coordinates of ``_gather``
    (5 x 12 x 3 multiply-adds with the normalised tables, then the 1/a, 1/b factors)."""
    ux = ti.Vector([0.0, 0.0, 0.0])
    uy = ti.Vector([0.0, 0.0, 0.0])
    rxx = ti.Vector([0.0, 0.0, 0.0])
    ryy = ti.Vector([0.0, 0.0, 0.0])
    rxy = ti.Vector([0.0, 0.0, 0.0])
    if ti.static(unroll):
        for k in ti.static(range(N_VEC)):
            _interpolate_k(tab, g, k, qe, ue, ux, uy, rxx, ryy, rxy)
    else:
        for k in range(N_VEC):  # run-time loop over the 12 nodal vectors
            _interpolate_k(tab, g, k, qe, ue, ux, uy, rxx, ryy, rxy)
    return ux * ia, uy * ib, rxx * (ia * ia), ryy * (ib * ib), rxy * (ia * ib)


@ti.func
def _interpolate_k(tab: ti.template(), g, k, qe, ue, ux: ti.template(), uy: ti.template(),
                   rxx: ti.template(), ryy: ti.template(), rxy: ti.template()):
    uk = ti.Vector([ue[3 * k], ue[3 * k + 1], ue[3 * k + 2]])
    qk = ti.Vector([qe[3 * k], qe[3 * k + 1], qe[3 * k + 2]])
    t = tab[g, k]
    ux += t[0] * uk
    uy += t[1] * uk
    rxx += t[2] * qk
    ryy += t[3] * qk
    rxy += t[4] * qk


@ti.func
def _point(geo, Sg, ia, ib, ux, uy, rxx, ryy, rxy):
    """Force coefficients and energy at one Gauss point from its interpolants (already per unit x, y).

    geo: the point's reference data (R_x, R_y, B_ab, weight); Sg: its section stiffness in the covariant
    components, the 21 entries of the symmetric 6 x 6 S_cov packed by ``_SYM``. Returns (Px, Py, Mxx, Myy, Mxy, W), already divided by the a, b factors
    of the derivatives they multiply and scaled by the weight w sqrt(det A) a b: the element force on
    nodal vector k is s_k (Px Nh_k,xi + Py Nh_k,eta + Mxx Nh_k,xixi + Myy Nh_k,etaeta + Mxy Nh_k,xieta)
    with the normalised tables Nh and s_k = [1, a, b]; W is the energy contribution.
    """
    Rx = ti.Vector([geo[0], geo[1], geo[2]])
    Ry = ti.Vector([geo[3], geo[4], geo[5]])
    wd = geo[9]
    rx = Rx + ux
    ry = Ry + uy
    # membrane strain, displacement form (exactly zero at u = 0): [e_xx, e_yy, 2 e_xy]
    ecov = ti.Vector([Rx.dot(ux) + 0.5 * ux.dot(ux), Ry.dot(uy) + 0.5 * uy.dot(uy),
                      Rx.dot(uy) + ux.dot(Ry) + ux.dot(uy)])
    # curvature change with the unit normal: [k_xx, k_yy, 2 k_xy]
    n = rx.cross(ry)
    nn = n.norm()
    nh = n / nn
    kcov = ti.Vector([nh.dot(rxx) - geo[6], nh.dot(ryy) - geo[7], 2.0 * (nh.dot(rxy) - geo[8])])
    # contravariant resultants [n^xx, n^yy, n^xy, m^xx, m^yy, m^xy] = S_cov [e_cov; k_cov], S_cov packed
    strain = ti.Vector([ecov[0], ecov[1], ecov[2], kcov[0], kcov[1], kcov[2]])
    stress = ti.Vector.zero(float, 6)
    for i in ti.static(range(6)):
        for j in ti.static(range(6)):
            stress[i] += Sg[_SYM[i][j]] * strain[j]
    W = 0.5 * strain.dot(stress)
    nm = ti.Vector([stress[0], stress[1], stress[2]])
    mm = ti.Vector([stress[3], stress[4], stress[5]])
    Px = nm[0] * rx + nm[2] * ry
    Py = nm[2] * rx + nm[1] * ry
    v = mm[0] * rxx + mm[1] * ryy + 2.0 * mm[2] * rxy
    w = (v - nh.dot(v) * nh) / nn
    Px += ry.cross(w)
    Py += w.cross(rx)
    return ((wd * ia) * Px, (wd * ib) * Py, (wd * mm[0] * ia * ia) * nh, (wd * mm[1] * ib * ib) * nh,
            (2.0 * wd * mm[2] * ia * ib) * nh, wd * W)


@ti.func
def _element_force(e, qe, ue, a, b, tab: ti.template(), geo: ti.template(), stiff: ti.template(),
                   n_gp: ti.template(), unroll: ti.template()):
    """(36-vector force dU_e/dq_e, energy U_e) of element e at the scaled coordinates (qe, ue)."""
    ia = 1.0 / a
    ib = 1.0 / b
    acc = ti.Vector.zero(float, N_COORD)
    We = 0.0
    for g in range(n_gp):
        # the interpolation sums are unrolled in both variants: the compact kernel's force call on 8
        # elements took 35 us instead of 50 for the same first-call cost; unrolling the scatter as well
        # gains nothing alone and, with this, triples the code generation (docs/performance.md)
        ux, uy, rxx, ryy, rxy = _interpolate(tab, g, qe, ue, ia, ib, True)
        Px, Py, Mxx, Myy, Mxy, W = _point(geo[e, g], stiff[e, g], ia, ib, ux, uy, rxx, ryy, rxy)
        We += W
        _scatter_point(tab, g, acc, Px, Py, Mxx, Myy, Mxy, unroll)
    _scale_rows(acc, a, b, unroll)
    return acc, We


@ti.func
def _scatter_point(tab: ti.template(), g, acc: ti.template(), Px, Py, Mxx, Myy, Mxy, unroll: ti.template()):
    """acc_k += Px Nh_k,xi + Py Nh_k,eta + ... over the 12 nodal vectors (before the s_k factors);
    unrolled, the accumulator stays in registers."""
    if ti.static(unroll):
        for k in ti.static(range(N_VEC)):
            _scatter_k(tab, g, k, acc, Px, Py, Mxx, Myy, Mxy)
    else:
        for k in range(N_VEC):
            _scatter_k(tab, g, k, acc, Px, Py, Mxx, Myy, Mxy)


@ti.func
def _scatter_k(tab: ti.template(), g, k, acc: ti.template(), Px, Py, Mxx, Myy, Mxy):
    t = tab[g, k]
    f = t[0] * Px + t[1] * Py + t[2] * Mxx + t[3] * Myy + t[4] * Mxy
    for c in ti.static(range(3)):
        acc[3 * k + c] += f[c]


@ti.func
def _scale_rows(acc: ti.template(), a, b, unroll: ti.template()):
    """The gradient factors s_k = [1, a, b] of the element-force rows."""
    if ti.static(unroll):
        for k in ti.static(range(N_VEC)):
            _scale_row_k(k, a, b, acc)
    else:
        for k in range(N_VEC):
            _scale_row_k(k, a, b, acc)


@ti.func
def _scale_row_k(k, a, b, acc: ti.template()):
    s = _gscale(k, a, b)
    for c in ti.static(range(3)):
        acc[3 * k + c] *= s


@ti.kernel
def force_gather(q: _nd_1, q0: _nd_1, conn: _nd_conn, size: _nd_2, tab: _nd_tab, geo: _nd_geo,
                 stiff: _nd_stiff, node_ptr: _nd_i32, node_slot: _nd_i32, fe: _nd_2,
                 force: _nd_1, We: _nd_1, n_gp: ti.template(), unroll: ti.template()):
    """Race-free elastic force dU/dq: element forces into fe, then every node sums its elements' rows in
    slot order; element energies into We (summed by numpy in element order). Bit-for-bit reproducible."""
    ti.loop_config(serialize=not unroll)  # the compact variant (small meshes): one thread
    for e in range(conn.shape[0]):
        a = size[e, 0]
        b = size[e, 1]
        qe, ue = _gather(q, q0, conn, e, a, b, unroll)
        acc, W = _element_force(e, qe, ue, a, b, tab, geo, stiff, n_gp, unroll)
        if ti.static(unroll):
            for k in ti.static(range(N_VEC)):  # static (12 x 3, each under Taichi's unrolling warning
                for c in ti.static(range(3)):  # limit of 32): acc stays in registers
                    fe[e, 3 * k + c] = acc[3 * k + c]
        else:
            for i in range(N_COORD):
                fe[e, i] = acc[i]
        We[e] = W
    ti.loop_config(serialize=not unroll)  # the compact variant (small meshes): one thread
    for n in range(node_ptr.shape[0] - 1):
        f = ti.Vector.zero(float, 9)
        for p in range(node_ptr[n], node_ptr[n + 1]):
            slot = node_slot[p]
            e = slot // 4
            base = 9 * (slot % 4)
            for c in ti.static(range(9)):
                f[c] += fe[e, base + c]
        for c in ti.static(range(9)):
            force[9 * n + c] = f[c]


@ti.kernel
def force_atomic(q: _nd_1, q0: _nd_1, conn: _nd_conn, size: _nd_2, tab: _nd_tab, geo: _nd_geo,
                 stiff: _nd_stiff, force: _nd_1, We: _nd_1, n_gp: ti.template(), unroll: ti.template()):
    """Elastic force with atomic adds into ``force`` (passed zeroed); the last bits vary between runs."""
    ti.loop_config(serialize=not unroll)  # the compact variant (small meshes): one thread
    for e in range(conn.shape[0]):
        a = size[e, 0]
        b = size[e, 1]
        qe, ue = _gather(q, q0, conn, e, a, b, unroll)
        acc, W = _element_force(e, qe, ue, a, b, tab, geo, stiff, n_gp, unroll)
        for k in ti.static(range(N_VEC)):  # static: acc stays in registers
            d = 9 * conn[e, k // 3] + 3 * (k % 3)
            for c in ti.static(range(3)):
                ti.atomic_add(force[d + c], acc[3 * k + c])
        We[e] = W


@ti.kernel
def tangent_columns(q: _nd_1, q0: _nd_1, conn: _nd_conn, size: _nd_2, tab: _nd_tab, geo: _nd_geo,
                    stiff: _nd_stiff, interp: _nd_interp, fbase: _nd_2, Ke: _nd_3,
                    rel: float, central: ti.i32, n_gp: ti.template(), unroll: ti.template()):
    """Element Hessians K_e = d2U_e/dq_e^2 (n_elem, 36, 36) by finite differences of the element force."""
    # 1. per element: the interpolants of the unperturbed state at every Gauss point (run-time loops:
    #    compiled in a fraction of the unrolled version's time, run once per tangent). The unperturbed
    #    element forces fbase (forward differences) are the force kernel's element blocks, computed by
    #    the caller (a copy of the element force here doubled the kernel's compile time)
    ti.loop_config(serialize=not unroll)  # the compact variant (small meshes): one thread
    for e in range(conn.shape[0]):
        a = size[e, 0]
        b = size[e, 1]
        qe, ue = _gather(q, q0, conn, e, a, b, False)
        for g in range(n_gp):
            ux, uy, rxx, ryy, rxy = _interpolate(tab, g, qe, ue, 1.0 / a, 1.0 / b, False)
            for c in ti.static(range(3)):
                interp[e, g][c] = ux[c]
                interp[e, g][3 + c] = uy[c]
                interp[e, g][6 + c] = rxx[c]
                interp[e, g][9 + c] = ryy[c]
                interp[e, g][12 + c] = rxy[c]
    # 2. one thread per (element, perturbed coordinate j = 3 k + c): perturbing it by h moves component
    #    c of the five interpolants by h s_k Nh_k,d / (a, b factors), so the perturbed state costs 5
    #    multiply-adds per Gauss point, not a gather and 180. Each thread owns column j of K_e, in a
    #    local 36-vector: no atomics. The scatter over the 12 nodal vectors is unrolled (the column
    #    stays in registers).
    ti.loop_config(serialize=not unroll)  # the compact variant (small meshes): one thread
    for e, j in ti.ndrange(conn.shape[0], N_COORD):
        a = size[e, 0]
        b = size[e, 1]
        ia = 1.0 / a
        ib = 1.0 / b
        k = j // 3
        h = rel
        if k % 3 == 0:  # a position coordinate: scale the step by the element size
            h = rel * ti.sqrt(a * b)
        sj = h * _gscale(k, a, b)  # the perturbation in the scaled coordinates of _gather
        ec = ti.Vector([0.0, 0.0, 0.0])  # unit vector of component j % 3 (no dynamic index: registers)
        for c in ti.static(range(3)):
            if j % 3 == c:
                ec[c] = 1.0
        col = ti.Vector.zero(float, N_COORD)
        for s in range(1 + central):
            sign = 1.0 - 2.0 * s
            acc = ti.Vector.zero(float, N_COORD)
            for g in range(n_gp):
                p = interp[e, g]
                t = tab[g, k] * (sign * sj)
                ux = ti.Vector([p[0], p[1], p[2]]) + (t[0] * ia) * ec
                uy = ti.Vector([p[3], p[4], p[5]]) + (t[1] * ib) * ec
                rxx = ti.Vector([p[6], p[7], p[8]]) + (t[2] * ia * ia) * ec
                ryy = ti.Vector([p[9], p[10], p[11]]) + (t[3] * ib * ib) * ec
                rxy = ti.Vector([p[12], p[13], p[14]]) + (t[4] * ia * ib) * ec
                Px, Py, Mxx, Myy, Mxy, W = _point(geo[e, g], stiff[e, g], ia, ib, ux, uy, rxx, ryy, rxy)
                _scatter_point(tab, g, acc, Px, Py, Mxx, Myy, Mxy, unroll)
            col += sign * acc
        _scale_rows(col, a, b, unroll)
        # 3. the difference quotient of column j: (f(+h) - f(0)) / h or (f(+h) - f(-h)) / (2 h)
        base = 1.0 - central  # fbase enters forward differences only
        inv = 1.0 / ((1.0 + central) * h)
        if ti.static(unroll):
            for k2 in ti.static(range(N_VEC)):
                for c in ti.static(range(3)):
                    i = 3 * k2 + c
                    Ke[e, i, j] = (col[i] - base * fbase[e, i]) * inv
        else:
            for i in range(N_COORD):
                Ke[e, i, j] = (col[i] - base * fbase[e, i]) * inv


# -- the Python side -----------------------------------------------------------------------------------
class ThinPlateKernels:
    """Elastic forces, strain energy and element FD tangent of a mesh of ANCF thin-plate elements.

    Built once per mesh (after ``runtime.init_taichi``): the per-mesh data are Taichi ndarrays handed to
    the module-level kernels at every launch, so no model compiles anything that another model (of any
    size, material or Gauss rule) compiled before, in this process or, through the offline cache, an
    earlier one. Coordinates are *full* (n_dofs = 9 n_nodes).

    Parameters
    ----------
    mesh : Mesh
    material : MaterialConfig or ShellSection
        An isotropic MaterialConfig (E in Pa, nu, thickness in m) or a per-element ShellSection
        (element/constitutive.py). Mass properties are not used here.
    gauss : int
        Points per direction of the tensor Gauss rule of the elastic terms (4 or 5 are usual).
    assembly : "gather" or "atomic"
        How element forces reach the global vector. "gather" (default): each element writes its block,
        then each node sums its elements' entries in a fixed order, so the force is bit-for-bit the same
        on every run and thread count. "atomic": each element adds its entries with atomic adds (the
        order, and so the last bits, vary between runs). docs/performance.md measures both.
    unroll : bool, optional
        The kernel variant: unrolled loops over the 12 nodal vectors (the element's vectors stay in
        registers: the fast one per element) or compact run-time loops (about 1.7x slower per element,
        a fraction of the per-process start-up). Default: unrolled from ``UNROLL_MIN_ELEMENTS`` elements.
    tangent : "kernel" or "copies", optional
        How the element tangents are taken: by the tangent kernel, or by the force kernel on perturbed
        copies of the elements (element/perturbed_copies.py: no tangent kernel to load in the process;
        about 1.5-2 times a tangent's cost, memory ``37 n_elem`` elements'). Default: copies below
        ``COPIES_TANGENT_BELOW`` elements. The two agree to the finite differences' round-off.
    """

    ASSEMBLY = ("gather", "atomic")

    def __init__(self, mesh, material, gauss: int = 4, assembly: str = "gather", unroll: bool | None = None,
                 tangent: str | None = None):
        self.gauss = check_int("gauss", gauss, 2, 10)
        self.assembly = check_choice("assembly", assembly, self.ASSEMBLY)
        self.n_elem = ne = mesh.n_elements
        # the kernel variant: unrolled (fast per element) or compact (a fraction of the start-up)
        self.unroll = bool(ne >= UNROLL_MIN_ELEMENTS) if unroll is None else bool(unroll)
        if tangent is None:
            tangent = "copies" if ne < COPIES_TANGENT_BELOW else "kernel"
        self.tangent = check_choice("tangent", tangent, TANGENTS)
        self._mesh = mesh
        self._copies: dict = {}  # scheme -> (PerturbedCopies, its force launch, its q and fe buffers)
        self.n_gp = ng = self.gauss**2
        self.n_dofs = mesh.n_dofs
        self.n_nodes = mesh.n_nodes
        self.np_float = np.float32 if _default_fp_is_f32() else np.float64  # numpy type of Taichi's float
        self.eps_machine = float(np.finfo(self.np_float).eps)
        fp = self.np_float
        # On the CPU every array is a numpy array that this object owns and updates in place, so the
        # launches are bound once (ancf_taichi/launch.py); elsewhere the constant data live on the device
        # as Taichi ndarrays and each launch is an ordinary kernel call.
        self.host_arrays = bound_launch_available()

        ref = reference_geometry(mesh, self.gauss)
        self.reference = ref
        tables, _, _, _ = shape_tables(self.gauss)  # (6, n_gp, 12)
        geo = np.concatenate([ref["R"].reshape(ne, ng, 6), ref["Bref"], ref["wdet"][..., None]], axis=-1)
        slots = np.argsort(mesh.elements.reshape(-1), kind="stable")  # (element * 4 + local node), by node
        counts = np.bincount(mesh.elements.reshape(-1), minlength=self.n_nodes)

        self._q0 = self._array(mesh.nodes.reshape(-1), fp)
        self._conn = self._array(mesh.elements, np.int32)
        self._size = self._array(mesh.size, fp)
        self._tab = self._array(np.moveaxis(tables[1:], 0, -1), fp, (5,))  # (n_gp, 12, 5) N_xi .. N_xieta
        self._geo_host = np.ascontiguousarray(geo, dtype=fp)
        self._geo = self._array(geo, fp, (N_GEO,))
        self._node_ptr = self._array(np.concatenate([[0], np.cumsum(counts)]), np.int32)
        self._node_slot = self._array(slots if slots.size else np.zeros(1), np.int32)
        self._fe = self._array(np.zeros((ne, N_COORD)), fp)  # element forces (gather assembly)
        self._stiff = None
        self.set_material(material)
        # the launch buffers: coordinates in, force, element energies and element tangents out
        self._q = np.zeros(self.n_dofs, dtype=fp)
        self._force = np.zeros(self.n_dofs, dtype=fp)
        self._We = np.zeros(ne, dtype=fp)
        common = (self._q, self._q0, self._conn, self._size, self._tab, self._geo, self._stiff)
        if self.assembly == "gather":
            self._force_launch = BoundLaunch(force_gather, *common, self._node_ptr, self._node_slot,
                                             self._fe, self._force, self._We, ng, self.unroll,
                                             bind=self.host_arrays)
        else:
            self._force_launch = BoundLaunch(force_atomic, *common, self._force, self._We, ng, self.unroll,
                                             bind=self.host_arrays)
        self._tangent_launch = None  # made on the first tangent, with its work arrays
        self.compile_times: dict = {}
        self._energy_q = None  # the full q whose element energies _energy_parts holds (set by the force call)

    def _array(self, array, dtype, element_shape=()):
        """A constant kernel argument: numpy (CPU, bound launches) or a Taichi ndarray (a device)."""
        array = np.ascontiguousarray(array, dtype=dtype)
        if self.host_arrays:
            return array
        shape = array.shape[: array.ndim - len(element_shape)]
        ti_dtype = ti.i32 if dtype == np.int32 else float
        if element_shape:
            ti_dtype = (ti.types.vector(element_shape[0], ti_dtype) if len(element_shape) == 1
                        else ti.types.matrix(*element_shape, ti_dtype))
        out = ti.ndarray(ti_dtype, shape=shape)
        out.from_numpy(array)
        return out

    # -- section ----------------------------------------------------------------------------------------
    def set_material(self, material) -> None:
        """The section stiffness from an isotropic MaterialConfig or a ShellSection (no recompilation)."""
        section = material if isinstance(material, ShellSection) else section_of_material(self.n_elem,
                                                                                         material)
        if section.n_elements != self.n_elem:
            raise InputError(f"the section has {section.n_elements} elements, the mesh {self.n_elem}")
        self._energy_q = None  # an energy summed with the old section is no longer valid
        self.section = section
        ref = self.reference
        S_cov = covariant_stiffness(ref, section)  # (n_elem, n_gp, 6, 6)
        packed = np.ascontiguousarray(S_cov[:, :, _I, _J], dtype=self.np_float)
        self._stiff_host = packed
        self._copies.clear()  # their repeated sections are the old ones
        if self._stiff is None:
            self._stiff = self._array(packed, self.np_float, (21,))
        elif self.host_arrays:
            np.copyto(self._stiff, packed)  # in place: the bound launches hold its address
        else:
            self._stiff.from_numpy(packed)

    # -- calls ------------------------------------------------------------------------------------------
    def _timed(self, name, fn, *args):
        first = name not in self.compile_times
        t0 = time.perf_counter()
        out = fn(*args)
        if first:
            ti.sync()
            self.compile_times[name] = time.perf_counter() - t0  # compile (or cache load) + first run
        return out

    def launch_force(self, q: np.ndarray, force: np.ndarray, We: np.ndarray) -> None:
        """One ordinary force-kernel launch on the caller's arrays q, force (n_dofs,) and We (n_elem,) of
        the Taichi float type (force zeroed for atomic assembly). The model uses the bound launch of
        ``gradient``; the benchmarks time this one beside it."""
        common = (q, self._q0, self._conn, self._size, self._tab, self._geo, self._stiff)
        if self.assembly == "gather":
            force_gather(*common, self._node_ptr, self._node_slot, self._fe, force, We, self.n_gp, self.unroll)
        else:
            force_atomic(*common, force, We, self.n_gp, self.unroll)

    def gradient(self, q_full: np.ndarray) -> np.ndarray:
        """(n_dofs,) dU/dq at the full coordinates q (the elastic force is its negative).

        The force kernel sums the strain energy as well; a following ``strain_energy`` at the same q (the
        integrators' energy balance after each step) returns it without another pass over the elements.
        """
        load_into(self._q, q_full)
        if self.assembly == "atomic":
            self._force.fill(0.0)
        if "force" in self.compile_times:
            self._force_launch()
        else:
            self._timed("force", self._force_launch)
        We = self._We if isinstance(self._We, np.ndarray) else self._We.to_numpy()
        # the element energies, summed when the energy is asked for (most force calls' never is)
        self._energy_parts = We.copy()
        self._energy_sum = None
        self._energy_q = np.array(q_full, dtype=np.float64)
        return self._force.astype(np.float64)  # a copy: the buffer is the next launch's output

    def strain_energy(self, q_full: np.ndarray) -> float:
        """U (J) at the full coordinates q (from the force kernel, which sums the element energies)."""
        q_full = np.asarray(q_full, dtype=np.float64)
        if self._energy_q is None or not np.array_equal(q_full, self._energy_q):
            self.gradient(q_full)
        if self._energy_sum is None:
            self._energy_sum = float(self._energy_parts.sum(dtype=np.float64))  # element order: reproducible
        return self._energy_sum

    def element_tangents(self, q_full: np.ndarray, scheme: str = "forward",
                         rel_step: float | None = None) -> np.ndarray:
        """(n_elem, 36, 36) element Hessians d2U_e/dq_e^2 by finite differences of the element force.

        ``scheme``: ``"forward"`` (37 element-force evaluations per element) or ``"central"`` (72).
        Step on coordinate j: h = rel_step * (sqrt(a b) for a position, 1 for a gradient coordinate),
        rel_step defaulting to eps^(1/2) (forward) or eps^(1/3) (central). Not symmetrised.
        """
        check_choice("tangent scheme", scheme, ("forward", "central"))
        central = 1 if scheme == "central" else 0
        if rel_step is None:
            rel_step = self.eps_machine ** (1.0 / 3.0 if central else 0.5)
        if self.tangent == "copies":
            return self._timed("tangent", self._copies_tangent, q_full, scheme, float(rel_step))
        load_into(self._q, q_full)
        self._make_tangent_launches()
        self._tangent_launch.set_scalar("rel", float(rel_step))
        self._tangent_launch.set_scalar("central", central)
        self._timed("tangent", self._run_tangent, central)
        return self._Ke.astype(np.float64)  # a copy: the buffer is the next launch's output

    def _copies_tangent(self, q_full, scheme: str, rel: float) -> np.ndarray:
        """The element tangents from the force kernel on perturbed copies of the elements."""
        if scheme not in self._copies:
            self._copies[scheme] = self._make_copies(scheme)
        copies, launch, qb, fe = self._copies[scheme]
        np.copyto(qb, copies.coordinates(q_full, rel).reshape(-1))
        launch()
        return copies.hessians(fe if isinstance(fe, np.ndarray) else fe.to_numpy())

    def _make_copies(self, scheme: str):
        """The batch of perturbed element copies (disconnected: 4 nodes each) and its force launch, the
        compact force kernel that the model has loaded already."""
        mesh, fp = self._mesh, self.np_float
        conn = np.asarray(mesh.elements, dtype=np.int64)
        j = np.arange(N_COORD)
        index = 9 * conn[:, j // 9] + j % 9  # element coordinate 9 node + 3 v + i (the force's order)
        scale = np.where(j % 9 < 3, np.sqrt(mesh.size[:, 0] * mesh.size[:, 1])[:, None], 1.0)
        copies = PerturbedCopies(index, scale, scheme, fp)
        nb = copies.n_batch
        q0 = copies.repeat(mesh.nodes.reshape(-1)[index]).reshape(-1)
        qb = np.zeros(nb * N_COORD, dtype=fp)
        fe = self._array(np.zeros((nb, N_COORD)), fp)
        launch = BoundLaunch(
            force_gather, qb, self._array(q0, fp), self._array(np.arange(4 * nb).reshape(nb, 4), np.int32),
            self._array(copies.repeat(mesh.size), fp), self._tab,
            self._array(copies.repeat(self._geo_host), fp, (N_GEO,)),
            self._array(copies.repeat(self._stiff_host), fp, (21,)),
            self._array(np.arange(4 * nb + 1), np.int32), self._array(np.arange(4 * nb), np.int32), fe,
            np.zeros(nb * N_COORD, dtype=fp), np.zeros(nb, dtype=fp), self.n_gp, False, bind=self.host_arrays)
        return copies, launch, qb, fe

    def _make_tangent_launches(self) -> None:
        """The tangent's work arrays and launches, on the first tangent."""
        if self._tangent_launch is not None:
            return
        self._interp = self._array(np.zeros((self.n_elem, self.n_gp, 15)), self.np_float, (15,))
        self._Ke = np.zeros((self.n_elem, N_COORD, N_COORD), dtype=self.np_float)
        self._tangent_launch = BoundLaunch(
            tangent_columns, self._q, self._q0, self._conn, self._size, self._tab, self._geo, self._stiff,
            self._interp, self._fe, self._Ke, 0.0, 0, self.n_gp, self.unroll, bind=self.host_arrays)
        self._base_launch = self._force_launch
        if self.assembly == "atomic":  # the element blocks come from the gather kernel
            self._base_launch = BoundLaunch(
                force_gather, self._q, self._q0, self._conn, self._size, self._tab, self._geo, self._stiff,
                self._node_ptr, self._node_slot, self._fe, np.zeros_like(self._force), np.zeros_like(self._We),
                self.n_gp, self.unroll, bind=self.host_arrays)

    def _run_tangent(self, central: int) -> None:
        if not central:  # the unperturbed element forces into self._fe (from self._q, as the tangent)
            self._base_launch()
        self._tangent_launch()

    def launch_tangent(self, q: np.ndarray, Ke: np.ndarray, rel_step: float, central: int) -> None:
        """One ordinary tangent-kernel launch into the caller's Ke (n_elem, 36, 36) (benchmarks)."""
        self._make_tangent_launches()  # the interpolant work array
        if not central:
            force_gather(q, self._q0, self._conn, self._size, self._tab, self._geo, self._stiff, self._node_ptr,
                         self._node_slot, self._fe, np.empty(self.n_dofs, dtype=self.np_float),
                         np.empty(self.n_elem, dtype=self.np_float), self.n_gp, self.unroll)
        tangent_columns(q, self._q0, self._conn, self._size, self._tab, self._geo, self._stiff, self._interp,
                        self._fe, Ke, float(rel_step), int(central), self.n_gp, self.unroll)


def _default_fp_is_f32() -> bool:
    from ..runtime import taichi_settings

    key = taichi_settings()
    return key is not None and key[1] == "f32"
