"""Loads, steps and composite sections of a CalculiX shell model, and the ``.inp`` text
(overview: :mod:`ancf_taichi.io.calculix`)."""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError, check_choice, check_int, check_positive
from .calculix_mesh import COLLAR_STIFFNESS, ShellModel, _edge_paths, _shell_shape

# -- loads ------------------------------------------------------------------------------------------------
@dataclass
class ShellLoads:
    """Loads of a case on a shell mesh: gravity (m/s^2) on the blade elements and nodal forces (N)."""

    gravity: np.ndarray
    nodal: dict  # node row -> (3,) force, N
    resultants: dict  # "gravity", "aero", "point", "edge" -> (3,) N

    @property
    def applied_load(self) -> np.ndarray:
        """(3,) resultant of all loads at load factor 1, N."""
        return np.sum(list(self.resultants.values()), axis=0) if self.resultants else np.zeros(3)


def _add(nodal: dict, node: int, f) -> None:
    nodal[int(node)] = nodal.get(int(node), np.zeros(3)) + np.asarray(f, dtype=float)


def aero_line_force(mesh, cfg, y_local, elem: int, x: float):
    """(n, 3) aerodynamic force per unit span (N/m) at local points (x, y_local) of ``elem`` on the load
    line: :func:`ancf_taichi.loads.aero.line_force_per_span`, the formula the ANCF model uses."""
    from ..element.shape import shape_functions
    from ..loads.aero import line_force_per_span

    y_local = np.atleast_1d(np.asarray(y_local, dtype=float))
    a, b = mesh.size[elem]
    r = shape_functions(np.full_like(y_local, x), y_local, a, b) @ mesh.element_coordinates()[elem].reshape(12, 3)
    return line_force_per_span(mesh, cfg, r)[0]


def _aero_nodal(mesh, smesh: ShellModel, cfg, nodal: dict, gauss: int = 4) -> np.ndarray:
    """Consistent nodal forces int N^T f dy of the line load over the shell elements it crosses."""
    from ..geometry.blade import chord_line

    if smesh.info.get("spacing", "parametric") != "parametric":
        raise InputError("loads.aero on a CalculiX shell mesh needs crosscheck spacing = \"parametric\" "
                         f"(got {smesh.info['spacing']!r}): the load line is placed by element coordinates")
    s = smesh.subdivisions
    S = smesh.info["grid_per_edge"]
    seg = S // s  # grid points per shell element edge minus one (2 for S8R)
    gp, gw = np.polynomial.legendre.leggauss(gauss)
    total = np.zeros(3)
    for elem, x, b in chord_line(mesh, cfg.line):
        a = mesh.size[elem, 0]
        u = x / a * s  # in shell elements along x
        ii = min(int(math.floor(u)), s - 1)
        xi = 2.0 * (u - ii) - 1.0
        for jj in range(s):
            eta_pts = gp
            y_loc = (jj + 0.5 * (eta_pts + 1.0)) * b / s
            f = aero_line_force(mesh, cfg, y_loc, elem, x)  # (g, 3) per unit span
            g = smesh.grid[elem]
            J, I = seg * jj, seg * ii
            if seg == 2:
                conn = [g[J, I], g[J, I + 2], g[J + 2, I + 2], g[J + 2, I], g[J, I + 1], g[J + 1, I + 2],
                        g[J + 2, I + 1], g[J + 1, I]]
            else:
                conn = [g[J, I], g[J, I + 1], g[J + 1, I + 1], g[J + 1, I]]
            for k in range(len(gp)):
                N, _ = _shell_shape(xi, gp[k], len(conn))
                fk = gw[k] * 0.5 * (b / s) * f[k]  # dy = (b / s) / 2 d(eta)
                for node, Nn in zip(conn, N):
                    if Nn != 0.0:
                        _add(nodal, node, Nn * fk)
                total += fk
    return total


def _edge_nodal(mesh, smesh: ShellModel, edge: str, force, nodal: dict) -> np.ndarray:
    """A total force spread uniformly per unit reference length along a plate edge, consistently."""
    from ..loads.concentrated import edge_length

    force = np.asarray(force, dtype=float)
    L0 = edge_length(mesh, edge)
    S = smesh.info["grid_per_edge"]
    seg = S // smesh.subdivisions
    weights = [1 / 6, 4 / 6, 1 / 6] if seg == 2 else [0.5, 0.5]
    paths = {side: path for (_, path, _), side in zip(_edge_paths(S), ("y_min", "x_max", "y_max", "x_min"))}
    for elem, side in mesh.info["edges"][edge]:
        path = paths[side]
        pts = smesh.nodes[[smesh.grid[elem, j, i] for j, i in path]]
        for k in range(0, S, seg):
            length = np.linalg.norm(np.diff(pts[k:k + seg + 1], axis=0), axis=1).sum()
            for m, wgt in enumerate(weights):
                j, i = path[k + m]
                _add(nodal, smesh.grid[elem, j, i], wgt * length / L0 * force)
    return force


def shell_mass(smesh: ShellModel, material) -> float:
    """Mass of the blade shell elements from their area, kg: rho t A of the isotropic ``material``, or
    sum of areal density times area where ``smesh.info["areal_density"]`` (per shell element, laminated
    skins) is set."""
    rho_a = smesh.info.get("areal_density")
    if rho_a is None:
        return material.rho * material.thickness * smesh.area()
    return float(sum(r * smesh.area(smesh.elements[k:k + 1]) for k, r in enumerate(rho_a)))


def shell_loads(case, mesh, smesh: ShellModel) -> ShellLoads:
    """The loads of ``case.loads`` on the shell mesh (load factor 1)."""
    loads = case.loads
    nodal: dict = {}
    res = {}
    g = np.asarray(loads.gravity, dtype=float)
    if np.any(g):
        res["gravity"] = shell_mass(smesh, case.material) * g
    if loads.aero is not None:
        res["aero"] = _aero_nodal(mesh, smesh, loads.aero, nodal)
    if loads.point:
        res["point"] = np.zeros(3)
        for p in loads.point:
            if p.point not in smesh.points:
                raise InputError(f"point {p.point!r} is not a named point of this mesh; known: "
                                 f"{sorted(smesh.points)}")
            _add(nodal, smesh.points[p.point], p.force)
            res["point"] = res["point"] + np.asarray(p.force, dtype=float)
    if loads.edge:
        if smesh.grid is None:
            raise InputError("loads.edge on this CalculiX shell mesh is not supported (it has no ANCF "
                             "sample grid: windIO blades)")
        res["edge"] = np.zeros(3)
        for e in loads.edge:
            res["edge"] = res["edge"] + _edge_nodal(mesh, smesh, e.edge, e.force, nodal)
    return ShellLoads(gravity=g, nodal=nodal, resultants=res)


# -- decks ------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Step:
    """One analysis of a deck.

    kind : "static", "frequency" or "dynamic"
    nlgeom : geometric nonlinearity (static; dynamic steps are always NLGEOM)
    levels : static load factors, one ``*STEP`` each (continuing from the last); results at each end
    n_modes : frequency
    t_end, dt, alpha : dynamic: duration (s), largest time increment (s), HHT alpha in [-1/3, 0]
    level : dynamic: load factor of the suddenly applied loads
    """

    kind: str = "static"
    nlgeom: bool = False
    levels: tuple = (1.0,)
    n_modes: int = 6
    t_end: float = 2.0
    dt: float = 0.01
    alpha: float = -0.05
    level: float = 1.0

    def __post_init__(self):
        check_choice("step kind", self.kind, ("static", "frequency", "dynamic"))
        if self.kind == "static":
            if not self.levels or any(float(x) <= 0 for x in self.levels):
                raise InputError(f"static load levels {self.levels!r} must be positive")
        check_int("n_modes", self.n_modes, 1, 1000)
        check_positive("t_end", self.t_end)
        check_positive("dt", self.dt)


def _fmt(x: float) -> str:
    return f"{float(x):.12g}"


def _id_lines(ids, per_line: int = 16) -> list:
    ids = [str(int(i) + 1) for i in ids]
    return [", ".join(ids[k:k + per_line]) + "," for k in range(0, len(ids), per_line)]


# -- composite sections -----------------------------------------------------------------------------------
#: transverse properties a ply may leave out, for the expanded (3-D) shells: E3 = E2, nu13 = nu12,
#: G13 = G12, nu23 = NU23_DEFAULT, G23 = E2 / (2 (1 + nu23)) (transversely isotropic about the fibre)
NU23_DEFAULT = 0.3


#: ``transverse_shear = "rigid"``: the plies' G13 and G23 times this (the shear-rigid counterpart of the
#: Kirchhoff-Love ANCF element; docs/windio.md "Transverse shear")
RIGID_SHEAR_FACTOR = 100.0
TRANSVERSE_SHEAR = ("file", "rigid")


def _material_lines(name: str, m, transverse_shear: str = "file") -> list:
    """``*MATERIAL`` of a ply (materials.Ply): isotropic, or ``TYPE=ENGINEERING CONSTANTS``;
    ``transverse_shear = "rigid"`` multiplies G13 and G23 by RIGID_SHEAR_FACTOR (an isotropic ply is then
    written by engineering constants with G12 = E / (2 (1 + nu)))."""
    L = [f"*MATERIAL, NAME={name}"]
    rigid = RIGID_SHEAR_FACTOR if transverse_shear == "rigid" else 1.0
    if m.is_isotropic and rigid == 1.0:
        L += ["*ELASTIC", f"{_fmt(m.E1)}, {_fmt(m.nu12)}"]
    elif m.is_isotropic:
        E, nu = m.E1, m.nu12
        G = E / (2.0 * (1.0 + nu))
        L += ["*ELASTIC, TYPE=ENGINEERING CONSTANTS",
              ", ".join(_fmt(x) for x in (E, E, E, nu, nu, nu, G, rigid * G)) + ",", f"{_fmt(rigid * G)}"]
    else:
        nu23 = NU23_DEFAULT if m.nu23 is None else m.nu23
        E3 = m.E2 if m.E3 is None else m.E3
        nu13 = m.nu12 if m.nu13 is None else m.nu13
        G13 = m.G12 if m.G13 is None else m.G13
        G23 = m.E2 / (2.0 * (1.0 + nu23)) if m.G23 is None else m.G23
        L += ["*ELASTIC, TYPE=ENGINEERING CONSTANTS",
              ", ".join(_fmt(x) for x in (m.E1, m.E2, E3, m.nu12, nu13, nu23, m.G12, rigid * G13)) + ",",
              f"{_fmt(rigid * G23)}"]
    return L + ["*DENSITY", _fmt(m.rho)]


def shell_frames(smesh: ShellModel, ref_dirs: np.ndarray) -> np.ndarray:
    """(n_shell, 3, 3) rows e1, e2, n at each blade shell element's centre: n from the element's node
    order (outward, as the ANCF element's), e1 the reference direction of its ANCF element projected on
    the element, e2 = n x e1 (the laminate frame of materials/regions.py, sampled per shell element)."""
    nn = smesh.elements.shape[1]
    _, dN = _shell_shape(0.0, 0.0, nn)
    X = smesh.nodes[smesh.elements]  # (n_el, nn, 3)
    g1, g2 = np.einsum("k,ekc->ec", dN[0], X), np.einsum("k,ekc->ec", dN[1], X)
    n = np.cross(g1, g2)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    d = np.asarray(ref_dirs, float)[smesh.source_element]
    e1 = d - np.sum(d * n, axis=1, keepdims=True) * n
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    return np.stack([e1, np.cross(n, e1), n], axis=1)


#: deepest fraction of the local radius of curvature the laminate may reach inward of the meshed surface
#: in CalculiX's expansion (``fitted_offsets``)
MAX_INWARD_DEPTH = 0.5


def convex_curvature(smesh: ShellModel) -> np.ndarray:
    """(n_shell,) largest curvature (1/m) of each blade shell element's edges that bends *towards* its
    outward normal (a convex surface, on which a laminate laid inward converges): 8 (s . n) / L^2 of the
    edges' mid-side nodes (s: the mid node's distance from the chord, L the chord); 0 for 4-node
    elements and concave edges."""
    if not smesh.quadratic:
        return np.zeros(smesh.n_elements)
    X = smesh.nodes[smesh.elements]
    _, dN = _shell_shape(0.0, 0.0, 8)
    n = np.cross(np.einsum("k,ekc->ec", dN[0], X), np.einsum("k,ekc->ec", dN[1], X))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    kappa = np.zeros(smesh.n_elements)
    for a, b, m in ((0, 1, 4), (1, 2, 5), (2, 3, 6), (3, 0, 7)):
        sag = np.einsum("ec,ec->e", X[:, m] - 0.5 * (X[:, a] + X[:, b]), n)
        L2 = np.sum((X[:, b] - X[:, a]) ** 2, axis=1)
        kappa = np.maximum(kappa, 8.0 * sag / L2)
    return kappa


def fitted_offsets(smesh: ShellModel, laminates: list, max_depth: float = MAX_INWARD_DEPTH):
    """(n_shell,) CalculiX OFFSET of each blade shell element: the laminate's own (0.5 - z_ref / h: on
    windIO blades 0.5, all of it inward of the outer mould line) except where that puts the inner face
    deeper than ``max_depth`` times the local radius of a convex surface (:func:`convex_curvature`):
    there the laminate cannot lie inward of the surface without folding (CalculiX stops with
    "nonpositive jacobian"; the ANCF laminate, integrated on the reference surface with its curvature
    factor limited to 1/h, does not see it), and the offset is moved outward just enough,
    OFFSET = max_depth / (h kappa) - 0.5 (not below -0.5). Returns (offsets, changed mask)."""
    h = np.array([laminates[int(e)].thickness for e in smesh.source_element])
    own = np.array([0.5 - laminates[int(e)].z_reference / laminates[int(e)].thickness
                    for e in smesh.source_element])
    kappa = convex_curvature(smesh)
    depth = (0.5 + own) * h * kappa  # inner face depth / radius
    fit = np.maximum(-0.5, max_depth / np.maximum(h * kappa, 1e-300) - 0.5)
    changed = depth > max_depth
    return np.where(changed, np.minimum(own, fit), own), changed


def ply_materials(laminates, transverse_shear: str = "file") -> tuple[list, dict]:
    """The ``*MATERIAL`` cards of the distinct ply materials of ``laminates`` (in order of appearance)
    and each material's deck name, {name: "PLY_k"} (``transverse_shear`` as in :func:`_material_lines`)."""
    mats: dict = {}
    for lam in laminates:
        for p in lam.plies:
            mats.setdefault(p.material.name, p.material)
    mat_id = {name: f"PLY_{k + 1}" for k, name in enumerate(mats)}
    lines = []
    for name, m in mats.items():
        lines += _material_lines(mat_id[name], m, transverse_shear)
    return lines, mat_id


def laminate_section_lines(k: int, lam, e1, e2, offset: float, mat_id: dict) -> list:
    """Shell element ``k``'s (deck number) ELSET, orientations and ``*SHELL SECTION, COMPOSITE``: one
    rectangular orientation per distinct ply angle t (local x along the fibre, cos t e1 + sin t e2,
    local y = -sin t e1 + cos t e2, with e1, e2 the laminate frame's in-plane axes and n = e1 x e2
    outward: +t right-handed about the outward normal, as on the ANCF side), and the plies in *reverse*
    order (CalculiX's layer 1 lies on the negative-normal side; a layup lists them from the reference
    surface inward) with OFFSET ``offset``."""
    e1, e2 = np.asarray(e1, float), np.asarray(e2, float)
    L, ors = [], {}
    for p in lam.plies:
        if p.angle_deg in ors:
            continue
        t = np.radians(p.angle_deg)
        a = np.cos(t) * e1 + np.sin(t) * e2
        b = -np.sin(t) * e1 + np.cos(t) * e2
        ors[p.angle_deg] = f"OR{k}_{len(ors) + 1}"
        L += [f"*ORIENTATION, NAME={ors[p.angle_deg]}, SYSTEM=RECTANGULAR",
              ", ".join(_fmt(x) for x in np.concatenate([a, b]))]
    L += [f"*ELSET, ELSET=C{k}", f"{k},", f"*SHELL SECTION, ELSET=C{k}, COMPOSITE, OFFSET={_fmt(offset)}"]
    L += [f"{_fmt(p.thickness)}, , {mat_id[p.material.name]}, {ors[p.angle_deg]}" for p in reversed(lam.plies)]
    return L


def composite_lines(smesh: ShellModel, laminates: list, ref_dirs: np.ndarray, offset: str = "laminate",
                    transverse_shear: str = "file") -> list:
    """``*MATERIAL``, ``*ORIENTATION`` and ``*SHELL SECTION, COMPOSITE`` cards of the blade elements.

    ``laminates``: one materials.Laminate per *ANCF* element, ``ref_dirs`` (n_ancf, 3) their fibre
    reference directions. Per shell element: :func:`laminate_section_lines` in its laminate frame, with
    OFFSET = 0.5 - z_top / h (0.5: the meshed outer surface is the laminate's top face, the plies lie
    inward; notes in docs/validation.md). No ``*NORMAL`` cards (ccx 2.20 crashes on them with composite
    sections). ``offset = "mid"`` writes OFFSET = 0 (the laminate centred on the meshed surface; diagnosis only);
    ``"fitted"``: :func:`fitted_offsets` (the laminate's own offset except where it cannot fit inward of
    a tightly curved convex surface).
    """
    plies, mat_id = ply_materials(laminates, transverse_shear)
    L = ["** composite plies: " + ", ".join(f"{mat_id[n]} = {n}" for n in mat_id)] + plies
    frames = shell_frames(smesh, ref_dirs)
    if offset == "fitted":
        offsets, changed = fitted_offsets(smesh, laminates)
        smesh.info["offset_fitted_elements"] = int(changed.sum())
        L.append(f"** {int(changed.sum())} elements with an offset moved outward (laminate deeper than "
                 f"{MAX_INWARD_DEPTH} of the local radius)")
    for k in range(smesh.n_elements):
        lam = laminates[int(smesh.source_element[k])]
        e1, e2, _ = frames[k]
        off = {"laminate": 0.5 - lam.z_reference / lam.thickness, "mid": 0.0}.get(offset)
        L += laminate_section_lines(k + 1, lam, e1, e2, offsets[k] if off is None else off, mat_id)
    return L


def deck_text(smesh: ShellModel, material, loads: ShellLoads, steps, heading: str = "ancf_taichi", *,
              laminates: list | None = None, ref_dirs: np.ndarray | None = None,
              offset: str = "laminate", transverse_shear: str = "file") -> str:
    """The ``.inp`` text: the model once, then ``steps`` (a list of :class:`Step`). ``laminates``,
    ``ref_dirs``, ``offset``, ``transverse_shear``: composite sections (:func:`composite_lines`).

    Sets: NALL, BLADE (elements), COLLAR, ROOT, HELD (root and collar, translations held), TIP (the
    named points' nodes), LOADED (nodes with concentrated loads). Output per step: ``*NODE PRINT`` U of
    TIP, total RF of HELD, the blade's total mass (``*EL PRINT`` EMAS, static steps) and ``*NODE FILE`` U.
    """
    et = smesh.element_type
    L = ["*HEADING", heading, "** written by ancf_taichi.io.calculix: " +
         f"{smesh.n_elements} {et} from {smesh.info['ancf_elements']} ANCF elements, "
         f"s = {smesh.subdivisions}, collar {len(smesh.collar_elements)} elements", "*NODE, NSET=NALL"]
    L += [f"{k + 1}, {_fmt(x)}, {_fmt(y)}, {_fmt(z)}" for k, (x, y, z) in enumerate(smesh.nodes)]
    L.append(f"*ELEMENT, TYPE={et}, ELSET=BLADE")
    L += [f"{k + 1}, " + ", ".join(str(int(n) + 1) for n in c) for k, c in enumerate(smesh.elements)]
    n0 = smesh.n_elements
    if len(smesh.collar_elements):
        L.append(f"*ELEMENT, TYPE={et}, ELSET=COLLAR")
        L += [f"{n0 + k + 1}, " + ", ".join(str(int(n) + 1) for n in c)
              for k, c in enumerate(smesh.collar_elements)]
    for name, ids in (("ROOT", smesh.root), ("HELD", smesh.held),
                      ("TIP", sorted(set(smesh.points.values()))), ("LOADED", sorted(loads.nodal))):
        if len(ids):
            L.append(f"*NSET, NSET={name}")
            L += _id_lines(ids)
    for name, node in smesh.points.items():
        L += [f"*NSET, NSET={name.upper()}", f"{node + 1},"]
    E, nu, rho, t = material.E, material.nu, material.rho, material.thickness
    if laminates is None:
        L += ["*MATERIAL, NAME=BLADE_MAT", "*ELASTIC", f"{_fmt(E)}, {_fmt(nu)}", "*DENSITY", _fmt(rho),
              "*SHELL SECTION, ELSET=BLADE, MATERIAL=BLADE_MAT", _fmt(t)]
    else:  # the collar: isotropic, 100 x the stiffest ply modulus, the root laminates' mean thickness
        L += composite_lines(smesh, laminates, ref_dirs, offset, transverse_shear)
        root_lams = [laminates[int(e)] for e in np.unique(smesh.source_element)]
        E = max(p.material.E1 for lam in root_lams for p in lam.plies)
        nu = 0.3
        t = float(np.mean([lam.thickness for lam in root_lams]))
        rho = float(np.mean([lam.areal_density for lam in root_lams])) / t
    if len(smesh.collar_elements):
        L += ["*MATERIAL, NAME=COLLAR_MAT", "*ELASTIC", f"{_fmt(COLLAR_STIFFNESS * E)}, {_fmt(nu)}",
              "*DENSITY", _fmt(rho), "*SHELL SECTION, ELSET=COLLAR, MATERIAL=COLLAR_MAT", _fmt(t)]
    if len(smesh.held):
        L += ["*BOUNDARY", "HELD, 1, 3"]
    if len(smesh.hinges):
        L.append("** hinge joints: coincident nodes with equal translations, rotations free")
        L.append("*EQUATION")
        for n1, n2 in smesh.hinges:
            for c in (1, 2, 3):
                L += ["2", f"{n1 + 1}, {c}, 1., {n2 + 1}, {c}, -1."]
    g = np.asarray(loads.gravity, dtype=float)
    gmag = float(np.linalg.norm(g))
    steps = list(steps)
    if any(st.kind == "dynamic" for st in steps):
        t_end = max(st.t_end for st in steps if st.kind == "dynamic")
        L += ["*AMPLITUDE, NAME=SUDDEN", f"0., 1., {_fmt(10 * t_end)}, 1."]

    def load_lines(factor: float, amplitude: str | None = None) -> list:
        amp = f", AMPLITUDE={amplitude}" if amplitude else ""
        out = []
        if gmag > 0:
            out += [f"*DLOAD, OP=NEW{amp}",
                    f"BLADE, GRAV, {_fmt(factor * gmag)}, " + ", ".join(_fmt(c / gmag) for c in g)]
        if loads.nodal:
            out.append(f"*CLOAD, OP=NEW{amp}")
            for node in sorted(loads.nodal):
                for c in range(3):
                    f = factor * loads.nodal[node][c]
                    if f != 0.0:
                        out.append(f"{node + 1}, {c + 1}, {_fmt(f)}")
        return out

    def outputs(emas: bool, frequency: int | None = None, file_frequency: int | None = None) -> list:
        fr = f", FREQUENCY={frequency}" if frequency else ""
        ffr = f", FREQUENCY={file_frequency}" if file_frequency else ""
        out = [f"*NODE FILE, OUTPUT=2D{ffr}", "U"]
        if smesh.points:
            out += [f"*NODE PRINT, NSET=TIP{fr}", "U"]
        if len(smesh.held):
            out += [f"*NODE PRINT, NSET=HELD, TOTALS=ONLY{fr}", "RF"]
        if emas:
            out += ["*EL PRINT, ELSET=BLADE, TOTALS=ONLY", "EMAS"]
        return out

    for st in steps:
        if st.kind == "frequency":
            L += ["*STEP", "*FREQUENCY", f"{st.n_modes}", "*NODE FILE, OUTPUT=2D", "U", "*END STEP"]
        elif st.kind == "static":
            levels = [float(x) for x in st.levels] if st.nlgeom else [float(st.levels[0])]
            for k, lam in enumerate(levels):
                if st.nlgeom:
                    L += ["*STEP, NLGEOM, INC=1000", "*STATIC", "0.25, 1., 1e-6, 0.5"]
                else:
                    L += ["*STEP", "*STATIC"]
                L += load_lines(lam) + outputs(k == 0) + ["*END STEP"]
        else:
            n_inc = max(1, int(round(st.t_end / st.dt)))
            dt = st.t_end / n_inc
            # automatic increments no longer than dt (ccx cuts them where Newton struggles)
            L += [f"*STEP, NLGEOM, INC={100 * n_inc}", f"*DYNAMIC, ALPHA={_fmt(st.alpha)}",
                  f"{_fmt(dt)}, {_fmt(st.t_end)}, {_fmt(dt * 1e-4)}, {_fmt(dt)}"]
            L += load_lines(st.level, "SUDDEN") + outputs(False, 1, max(1, n_inc // 20)) + ["*END STEP"]
    return "\n".join(L) + "\n"


def write_deck(path, smesh: ShellModel, material, loads: ShellLoads, steps, heading: str = "ancf_taichi",
               **composite) -> Path:
    """Write :func:`deck_text` to ``path`` (atomically) and return the path (``composite``: laminates
    and ref_dirs, see :func:`deck_text`)."""
    from .results import _atomic_write_bytes

    path = Path(path)
    _atomic_write_bytes(path, deck_text(smesh, material, loads, steps, heading, **composite).encode("ascii"))
    return path
