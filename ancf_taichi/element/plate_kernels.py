"""Taichi kernels of the ANCF thin-plate element (element/thin_plate.py describes the element and holds
ThinPlateKernels, which owns the per-model arrays and launches these): elastic forces with the strain
energy, and the finite-difference tangent (paper Sec. 5.2, Eqs 31-35; docs/theory.md).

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

import numpy as np
import taichi as ti

from ..runtime import prepare_front_end

prepare_front_end()  # before the decorators below: they run Taichi's class-body test at import

N_COORD = 36  # coordinates per element
N_VEC = 12  # nodal vectors per element
N_GEO = 10  # per-Gauss-point reference data: R_x (3), R_y (3), B_xx, B_yy, B_xy, w sqrt(det A) a b

_nd_1 = ti.types.ndarray(ndim=1)  # q, q0, force (n_dofs,); We (n_elem,)
_nd_2 = ti.types.ndarray(ndim=2)  # size (n_elem, 2); fe, fbase (n_elem, 36)
_nd_3 = ti.types.ndarray(ndim=3)  # Ke (n_elem, 36, 36)
_nd_conn = ti.types.ndarray(dtype=ti.i32, ndim=2)  # (n_elem, 4)
_nd_i32 = ti.types.ndarray(dtype=ti.i32, ndim=1)  # node_ptr, node_slot
_nd_tab = ti.types.ndarray(dtype=ti.types.vector(5, float), ndim=2)  # (n_gp, 12) normalised N_xi .. N_xieta
_nd_geo = ti.types.ndarray(dtype=ti.types.vector(N_GEO, float), ndim=2)  # (n_elem, n_gp)
_nd_stiff = ti.types.ndarray(dtype=ti.types.vector(21, float), ndim=2)  # (n_elem, n_gp) packed S_cov
# index of entry (i, j) of a symmetric 6 x 6 matrix in its packed 21-vector (upper triangle, row by row)
PACKED_I, PACKED_J = np.triu_indices(6)  # S_cov's entries in their packed order (the upper triangle)
_SYM = [[0] * 6 for _ in range(6)]
for _n, (_i, _j) in enumerate(zip(PACKED_I, PACKED_J)):
    _SYM[_i][_j] = _SYM[_j][_i] = _n
_nd_interp = ti.types.ndarray(dtype=ti.types.vector(15, float), ndim=2)  # (n_elem, n_gp)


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
