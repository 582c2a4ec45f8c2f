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

The Taichi kernels themselves (compiled once for every mesh and material, their two variants, the
race-free assembly) are in element/plate_kernels.py; this module holds the reference geometry and
:class:`ThinPlateKernels`, the per-model data and launches.
"""
# no "from __future__ import annotations": Taichi reads the kernel argument annotations as types

import logging
import time

import numpy as np
import taichi as ti

from ..errors import InputError, check_choice, check_int
from ..launch import BoundLaunch, bound_launch_available, load_into
from .constitutive import ShellSection, covariant_stiffness, section_of_material
from .perturbed_copies import PerturbedCopies
from .plate_kernels import (N_COORD, N_GEO, N_VEC, PACKED_I, PACKED_J, force_atomic, force_gather,
                            tangent_columns)
from .quadrature import element_tables, shape_tables

log = logging.getLogger(__name__)

# Meshes with fewer elements use the compact kernels (run-time loops over the nodal vectors): slower per
# element, but a fraction of the unrolled kernels' per-process front end and code generation, which is
# what a small model's run costs (docs/performance.md, "Small models")
UNROLL_MIN_ELEMENTS = 32
# Meshes with fewer elements take their tangent from the force kernel on perturbed copies of the elements
# (element/perturbed_copies.py): the tangent kernel's first call in a process (0.15 s) is never paid
COPIES_TANGENT_BELOW = UNROLL_MIN_ELEMENTS
TANGENTS = ("kernel", "copies")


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
        packed = np.ascontiguousarray(S_cov[:, :, PACKED_I, PACKED_J], dtype=self.np_float)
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
        self._timed("force", self._force_launch)
        # the element energies, summed when the energy is asked for (most force calls' never is)
        self._energy_parts = self._We.copy()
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
        return copies.hessians(_on_host(fe))

    def _make_copies(self, scheme: str):
        """The batch of perturbed element copies (disconnected: 4 nodes each) and its force launch, the
        compact force kernel that the model has loaded already."""
        mesh, fp = self._mesh, self.np_float
        position = np.arange(N_COORD) % 9 < 3  # element coordinate 9 node + 3 v + i: v = 0
        scale = np.where(position, np.sqrt(mesh.size[:, 0] * mesh.size[:, 1])[:, None], 1.0)
        copies = PerturbedCopies(mesh.element_dofs(), scale, scheme, fp)
        nb = copies.n_batch
        q0 = copies.repeat(mesh.element_coordinates()).reshape(-1)
        qb = np.zeros(nb * N_COORD, dtype=fp)
        fe = self._array(np.zeros((nb, N_COORD)), fp)
        launch = BoundLaunch(
            force_gather, qb, self._array(q0, fp), self._array(np.arange(4 * nb).reshape(nb, 4), np.int32),
            self._array(copies.repeat(mesh.size), fp), self._tab,
            self._array(copies.repeat(_on_host(self._geo)), fp, (N_GEO,)),
            self._array(copies.repeat(_on_host(self._stiff)), fp, (21,)),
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


def _on_host(array) -> np.ndarray:
    """A kernel argument as a numpy array: itself on the CPU, a copy of a device ndarray elsewhere."""
    return array if isinstance(array, np.ndarray) else array.to_numpy()


def _default_fp_is_f32() -> bool:
    from ..runtime import taichi_settings

    key = taichi_settings()
    return key is not None and key[1] == "f32"
