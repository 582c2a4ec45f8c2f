"""The ANCF thin-plate model of one mesh: mass, elastic and external forces, tangent, in free coordinates
(paper Sec. 5, Eqs 26-37; formulation in docs/theory.md).

Equations of motion (Eqs 26, 27) in the free coordinates q (full coordinates q_full = B q + q_fixed,
geometry/constraints.py)::

    M_red q'' = Q_k(q) + Q_e(q, t),   M_red = B^T M B,  Q_k = -dU/dq,  Q_e = B^T Q_e,full

The solvers see the model only through the narrow interface below (all in free coordinates)::

    n, q0, mass(), elastic_force(q), external_force(q, t), stiffness(q), strain_energy(q)

External loads: the constant ones of the LoadsConfig (gravity Eq. 37, point and edge loads Eq. 36) are
summed once into a full-coordinate vector; further loads (aerodynamics, follower or time-dependent loads)
are objects with a method ``force(model, q_full, t) -> (n_dofs,)`` added with :meth:`Model.add_load`; they
receive the *full* coordinates and return a *full*-coordinate generalised force.
"""
from __future__ import annotations

import logging
import time

import numpy as np
import scipy.sparse as sp

from .element.quadrature import surface_rule
from .errors import InputError, check_choice, check_int
from .geometry.constraints import build_constraints
from .loads.concentrated import edge_force, point_force, point_shape
from .loads.gravity import gravity_force

log = logging.getLogger(__name__)


def mass_matrix(mesh, areal_density, gauss: int = 6) -> sp.csr_matrix:
    """Constant consistent mass matrix (n_dofs, n_dofs), paper Eqs 28-30.

    M_e = rho t int N^T N |r0_x x r0_y| dx dy (the area element of the initially curved reference, the
    paper's |J|), Gauss rule gauss x gauss (>= 5: N^T N is of degree 6 in each direction, times |n0|).
    ``areal_density``: rho t in kg/m^2, a number or one per element (laminates: sum of rho t over the
    plies). Each element block is the 12 x 12 scalar matrix times the 3 x 3 identity.
    """
    gauss = check_int("mass gauss", gauss, 4, 20)
    N, dA = surface_rule(mesh, gauss)  # (n_elem, n_gp, 12), (n_elem, n_gp)
    mu = np.broadcast_to(np.asarray(areal_density, dtype=float), (mesh.n_elements,))
    m = np.einsum("e,eg,egk,egl->ekl", mu, dA, N, N)  # (n_elem, 12, 12)
    ne = mesh.n_elements
    vec_dofs = mesh.element_dofs().reshape(ne, 12, 3)  # coordinate of nodal vector k, component c
    rows = np.broadcast_to(vec_dofs[:, :, None, :], (ne, 12, 12, 3))
    cols = np.broadcast_to(vec_dofs[:, None, :, :], (ne, 12, 12, 3))
    vals = np.broadcast_to(m[:, :, :, None], (ne, 12, 12, 3))
    M = sp.coo_matrix(
        (vals.reshape(-1), (rows.reshape(-1), cols.reshape(-1))), shape=(mesh.n_dofs, mesh.n_dofs)
    ).tocsr()
    M.sum_duplicates()
    return M


class Model:
    """ANCF thin-plate model built once per mesh.

    Parameters
    ----------
    mesh : Mesh
    material : MaterialConfig
    loads : LoadsConfig or None
        Constant loads (gravity, point, edge). ``loads.aero`` is not handled here: the aerodynamic load
        object is added with :meth:`add_load`.
    gauss : int
        Points per direction of the elastic-force rule (4 or 5; 2 .. 10 accepted).
    reduced_order : bool
        Hold the in-plane gradient components (paper Sec. 7), see geometry/constraints.py.
    root_clamp : str
        ``"full"`` (default, the paper's: all 9 coordinates of a clamped node held) or ``"rotation"``
        (r, the along-edge gradient and the normal part of the cross-edge gradient held; the membrane
        strains at the clamp stay free), see geometry/constraints.py and docs/span_convergence.md.
    mass_gauss : int
        Points per direction of the mass and gravity rule (default 6).
    section : ShellSection or None
        Per-element stiffness (A, B, D) and areal density (element/constitutive.py); default the
        isotropic section of ``material``.
    tangent : str
        ``"forward"`` (default, 37 element-force evaluations per element) or ``"central"`` differences.
    junction : str or None
        Edges where plates meet at an angle (``mesh.junctions``: the sharp trailing edge of joined skins,
        the corners of plate assemblies): ``"bonded"`` (the angle kept by the energy term of
        element/junction.py) or ``"hinged"`` (the ties alone: r and the along-edge gradient shared, the
        plates free to rotate about the edge). None (default): bonded wherever the mesh has junctions.
        ``"bonded"`` on a mesh without junctions is an InputError.
    junction_beta : float
        k = beta max(D / h) of the bonded junctions (docs/theory.md, "Bonded junctions").

    Attributes
    ----------
    n : int                       number of free coordinates
    q0 : (n,)                     reference free coordinates
    q0_full : (n_dofs,)           reference full coordinates (the mesh's e0)
    constraints : Constraints     q_full = B q + q_fixed
    M_full, M_red : csr_matrix    full and reduced (B^T M B) mass matrices
    Q_const : (n_dofs,)           constant external force (full coordinates)
    loads : list                  extra load objects with ``force(model, q_full, t)``
    kernels : ThinPlateKernels    the plate elements' Taichi data and kernels
    section : ShellSection        the plate elements' section (stiffness, areal density)
    energy_terms : list           further energy terms (bonded junctions, ...), see add_energy_term
    stats : dict                  evaluation counts and wall times (s)
    """

    def __init__(self, mesh, material, loads=None, gauss: int = 4, reduced_order: bool = False, *,
                 mass_gauss: int = 6, tangent: str = "forward", root_clamp: str = "full", section=None,
                 junction: str | None = None, junction_beta: float | None = None):
        from .runtime import init_taichi, taichi_settings

        if taichi_settings() is None:
            log.warning("Taichi not initialised; initialising cpu/f64")
            init_taichi("cpu", "f64")
        from .element.constitutive import section_of_material
        from .element.assembly import TangentAssembler
        from .element.thin_plate import ThinPlateKernels

        self.mesh = mesh
        self.material = material
        self.loads_config = loads
        self.tangent_scheme = check_choice("tangent", tangent, ("forward", "central"))
        self.gauss = check_int("gauss", gauss, 2, 10)
        self.constraints = build_constraints(mesh, reduced_order=reduced_order, root_clamp=root_clamp)
        self.B = self.constraints.B
        self.BT = self.B.T.tocsr()
        self.n = self.constraints.n_free
        self.n_dofs = mesh.n_dofs
        self.q0_full = mesh.nodes.reshape(-1).astype(float).copy()
        self.q0 = self.constraints.restrict(self.q0_full).copy()

        t0 = time.perf_counter()
        self.section = section_of_material(mesh.n_elements, material) if section is None else section
        self.kernels = ThinPlateKernels(mesh, self.section, self.gauss)
        self.mass_gauss = mass_gauss
        self.M_full = mass_matrix(mesh, self.section.areal_density, mass_gauss)
        self.M_red = (self.BT @ self.M_full @ self.B).tocsr()
        self._assembler = TangentAssembler(mesh.element_dofs(), mesh.n_dofs, self.B)
        self._assembler_full = None
        self.energy_terms: list = []
        self._point_shapes: dict = {}  # name -> (N (12,), element dofs (36,)) of the named points
        self._term_assemblers: list = []  # one TangentAssembler (free coordinates) per energy term
        self._term_assemblers_full: list = []
        self._assemble_constant_loads()
        self.loads: list = []
        self.stats = {
            "setup_s": time.perf_counter() - t0,
            "n_force": 0, "t_force": 0.0,
            "n_tangent": 0, "t_tangent": 0.0,
            "n_energy": 0, "t_energy": 0.0,
            "n_external": 0, "t_external": 0.0,
        }
        self.junction = self._add_junctions(junction, junction_beta)
        log.info("model: %d elements, %d coordinates, %d free", mesh.n_elements, mesh.n_dofs, self.n)

    # -- coordinates -------------------------------------------------------------------------------------
    def expand(self, q: np.ndarray) -> np.ndarray:
        """Full coordinates (n_dofs,) of free coordinates q (n,)."""
        return self.constraints.expand(np.asarray(q, dtype=float))

    def _full(self, q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        if q.shape == (self.n_dofs,):
            return q
        if q.shape == (self.n,):
            return self.expand(q)
        raise ValueError(f"q has shape {q.shape}; expected ({self.n},) free or ({self.n_dofs},) full")

    # -- the solvers' interface (free coordinates) --------------------------------------------------------
    def mass(self) -> sp.csr_matrix:
        """(n, n) constant, symmetric positive definite mass matrix B^T M B."""
        return self.M_red

    def mass_factor(self):
        """The Cholesky factor (SPDFactor) of :meth:`mass`, made on the first call and kept while M is the
        same matrix: every integration of this model solves with it (ANCF's mass matrix is constant),
        instead of ordering and factorising M again at each start."""
        cached = getattr(self, "_mass_factor", None)
        if cached is None or cached[0] is not self.M_red:
            from .solvers.linalg import SPDFactor

            cached = self._mass_factor = (self.M_red, SPDFactor(self.M_red))
        return cached[1]

    def elastic_force(self, q: np.ndarray) -> np.ndarray:
        """(n,) Q_k = -dU/dq at free coordinates q (paper Eq. 31)."""
        return self.constraints.reduce_vector(self.elastic_force_full(self.expand(q)))

    def external_force(self, q: np.ndarray, t: float = 0.0) -> np.ndarray:
        """(n,) reduced external force B^T Q_e(q_full, t)."""
        if not self.loads:
            return self._Q_const_red.copy()
        return self.constraints.reduce_vector(self.external_force_full(self.expand(q), t))

    def stiffness(self, q: np.ndarray) -> sp.csr_matrix:
        """(n, n) symmetric tangent stiffness K = -dQ_k/dq = d2U/dq2 (B^T K B), element finite differences.

        q: free (n,) or full (n_dofs,) coordinates (full ones for a prescribed root motion, rotor.py)."""
        q_full = self._full(q)
        K = self._assembler.assemble(self._element_tangents(q_full))
        for term, assembler in zip(self.energy_terms, self._term_assemblers):
            K = K + assembler.assemble(term.element_tangents(q_full))
        return K

    def strain_energy(self, q: np.ndarray) -> float:
        """Strain energy U (J) at free (n,) or full (n_dofs,) coordinates q (plate elements and the
        further energy terms)."""
        t0 = time.perf_counter()
        q_full = self._full(q)
        U = self.kernels.strain_energy(q_full)
        for term in self.energy_terms:
            U += term.strain_energy(q_full)
        self.stats["n_energy"] += 1
        self.stats["t_energy"] += time.perf_counter() - t0
        return U

    # -- section and further energy terms ----------------------------------------------------------------
    def set_section(self, section) -> None:
        """Change the plate elements' ShellSection (stiffness and mass) without recompiling anything."""
        if section.n_elements != self.mesh.n_elements:
            raise InputError(f"the section has {section.n_elements} elements, the mesh {self.mesh.n_elements}")
        self.section = section
        self.kernels.set_material(section)
        self.M_full = mass_matrix(self.mesh, section.areal_density, self.mass_gauss)
        self.M_red = (self.BT @ self.M_full @ self.B).tocsr()
        self._assemble_constant_loads()  # gravity follows the new areal density
        if getattr(self, "junction_term", None) is not None:  # k = beta D / h follows the new D
            from .element.junction import section_junction_stiffness

            self.junction_term.set_stiffness(section_junction_stiffness(self.junction_term, section))

    def add_energy_term(self, term) -> None:
        """Add an energy term with its own elements (bonded junctions, ...), massless.

        ``term`` has ``element_dofs`` (n_term_elem, m) full-coordinate indices, ``gradient(q_full)`` ->
        (n_dofs,) dU/dq, ``strain_energy(q_full)`` -> float and ``element_tangents(q_full)`` ->
        (n_term_elem, m, m). Its force, energy and tangent join the plate elements' everywhere.
        """
        from .element.assembly import TangentAssembler

        for name in ("gradient", "strain_energy", "element_tangents"):
            if not callable(getattr(term, name, None)):
                raise TypeError(f"an energy term needs a method {name}(q_full)")
        self.energy_terms.append(term)
        self._term_assemblers.append(TangentAssembler(term.element_dofs, self.n_dofs, self.B))
        self._term_assemblers_full.append(None)

    # -- full-coordinate helpers ---------------------------------------------------------------------------
    def elastic_force_full(self, q_full: np.ndarray) -> np.ndarray:
        """(n_dofs,) Q_k = -dU/dq_full."""
        t0 = time.perf_counter()
        Q = self.kernels.gradient(q_full)  # a copy of the kernel's buffer: negated in place
        np.negative(Q, out=Q)
        for term in self.energy_terms:
            Q -= term.gradient(q_full)
        self.stats["n_force"] += 1
        self.stats["t_force"] += time.perf_counter() - t0
        return Q

    def external_force_full(self, q_full: np.ndarray, t: float = 0.0) -> np.ndarray:
        """(n_dofs,) constant loads plus the load objects' forces at (q_full, t)."""
        if not self.loads:
            return self.Q_const.copy()
        t0 = time.perf_counter()
        Q = self.Q_const.copy()
        for load in self.loads:
            Q += load.force(self, q_full, t)
        self.stats["n_external"] += 1
        self.stats["t_external"] += time.perf_counter() - t0
        return Q

    def stiffness_full(self, q_full: np.ndarray) -> sp.csr_matrix:
        """(n_dofs, n_dofs) symmetric tangent in full coordinates (singular: rigid-body modes)."""
        from .element.assembly import TangentAssembler

        q_full = np.asarray(q_full, dtype=float)
        if self._assembler_full is None:
            self._assembler_full = TangentAssembler(self.mesh.element_dofs(), self.n_dofs)
        K = self._assembler_full.assemble(self._element_tangents(q_full))
        for i, term in enumerate(self.energy_terms):
            if self._term_assemblers_full[i] is None:
                self._term_assemblers_full[i] = TangentAssembler(term.element_dofs, self.n_dofs)
            K = K + self._term_assemblers_full[i].assemble(term.element_tangents(q_full))
        return K

    def _element_tangents(self, q_full):
        t0 = time.perf_counter()
        Ke = self.kernels.element_tangents(q_full, self.tangent_scheme)
        self.stats["n_tangent"] += 1
        self.stats["t_tangent"] += time.perf_counter() - t0
        return Ke

    def set_constant_loads(self, loads) -> None:
        """Replace the constant loads (a LoadsConfig: gravity, point and edge loads) and reassemble them,
        keeping the model (one compile, one mass matrix) for several load cases."""
        self.loads_config = loads
        self._assemble_constant_loads()

    def _assemble_constant_loads(self) -> None:
        """Q_const (full) and its reduction from the LoadsConfig: gravity (Eq. 37, with the section's
        areal density), point and edge loads (Eq. 36)."""
        mesh, loads, g = self.mesh, self.loads_config, self.mass_gauss
        self.Q_const = np.zeros(mesh.n_dofs)
        if loads is not None:
            if any(loads.gravity):
                self.Q_const += gravity_force(mesh, self.section.areal_density, loads.gravity, g)
            for p in loads.point:
                self.Q_const += point_force(mesh, p.point, p.force)
            for e in loads.edge:
                self.Q_const += edge_force(mesh, e.edge, e.force, g)
        self._Q_const_red = self.BT @ self.Q_const

    def _add_junctions(self, junction, beta) -> str:
        """The bonded-junction term of the mesh's junction edges, if asked for; returns the kind used."""
        from .element.junction import JUNCTION_KINDS, bonded_junction_term

        n_j = int(np.asarray(self.mesh.junctions).reshape(-1, 4).shape[0])
        if junction is None:
            junction = "bonded" if n_j else "none"
        else:
            check_choice("geometry.junction", junction, JUNCTION_KINDS)
            if junction == "bonded" and n_j == 0:
                raise InputError(
                    "geometry.junction = 'bonded' but this mesh has no edges where plates meet at an angle "
                    "(open skins or a single plate); leave geometry.junction out or set it to 'hinged'"
                )
        self.junction_term = None
        if junction == "bonded":
            self.junction_term = bonded_junction_term(self.mesh, self.section, beta)
            self.add_energy_term(self.junction_term)
        return junction

    def add_load(self, load) -> None:
        """Add a load object with ``force(model, q_full, t) -> (n_dofs,)`` (aerodynamics, follower loads)."""
        if not callable(getattr(load, "force", None)):
            raise TypeError("a load object needs a method force(model, q_full, t)")
        self.loads.append(load)

    def point_position(self, name: str, q: np.ndarray) -> np.ndarray:
        """(3,) position of the named point for free (n,) or full (n_dofs,) coordinates q."""
        shape = self._point_shapes.get(name)
        if shape is None:  # the outputs ask at every step: the shape functions of a point are constant
            shape = self._point_shapes[name] = point_shape(self.mesh, name)
        N, dofs = shape
        return N @ self._full(q)[dofs].reshape(12, 3)

    def displacement(self, name: str, q: np.ndarray) -> np.ndarray:
        """(3,) displacement of the named point from the reference configuration."""
        return self.point_position(name, q) - self.point_position(name, self.q0_full)

    @property
    def total_mass(self) -> float:
        """Mass (kg) from M: 1^T M 1 over the x-position coordinates of all nodes (rigid translation)."""
        ix = 9 * np.arange(self.mesh.n_nodes)
        return float(self.M_full[ix][:, ix].sum())

    def root_reaction(self, q: np.ndarray, t: float = 0.0,
                      acceleration: np.ndarray | None = None) -> np.ndarray:
        """(3,) resultant force (N) that the support exerts on the structure at its clamped nodes.

        R = -sum over the clamped nodes' position coordinates of (Q_k + Q_e - M q''), the full-coordinate
        residual: at equilibrium every free row of Q_k + Q_e vanishes and the clamped rows are balanced by
        the support, Q_k + Q_e + R = 0. For a cantilever under a tip force F at equilibrium, R = -F.
        ``acceleration``: free (n,) accelerations, for the dynamic reaction (default: static).
        """
        q_full = self._full(q)
        res = self.elastic_force_full(q_full) + self.external_force_full(q_full, t)
        if acceleration is not None:
            res -= self.M_full @ self.constraints.expand_rate(np.asarray(acceleration, dtype=float))
        clamped = np.asarray(self.mesh.clamped, dtype=np.int64)
        if clamped.size == 0:
            raise InputError("root_reaction: the mesh has no clamped nodes")
        idx = 9 * clamped[:, None] + np.arange(3)[None, :]
        return -res[idx].sum(axis=0)

    @property
    def compile_times(self) -> dict:
        """Seconds of the first call of each kernel (compilation plus one run)."""
        return dict(self.kernels.compile_times)
