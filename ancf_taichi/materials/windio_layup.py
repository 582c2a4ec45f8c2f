"""Layups of a windIO blade's shell elements from the file's layers and materials (docs/windio.md).

Each element of the windIO mesh (geometry/windio_mesh.py) lies between two region boundaries around the
section, so one set of layers covers it. Its laminate is the file's layers, in the file's order (windIO
stacks them from the outer mould line inward), that cover the element's centre arc position ``nd`` at its
span centre ``s`` and have non-zero thickness there:

- thickness: ``thickness_at = "mean"`` (default) takes each layer's average over the element's span
  (4-point Gauss in s), the element's mass of the file's linearly interpolated thickness; ``"centre"``
  its thickness at the element's span centre, which overestimates the mass where the thickness has a
  kink inside the element (the 22-MW root buildup falls from 52 to 17 mm between s = 0.02 and 0.05:
  +3.3 % on the blade's mass at 20 sections, docs/windio.md). The ShellSection is constant per element
  either way (the kernels take one section per element);
- fibre angle: the layer's ``fiber_orientation`` (degrees) from the span direction (ref_dir = the
  blade's z axis projected on the element), positive about the outward normal;
- reference surface: the outer mould line for the skin and the TE panel (``reference = "outer"``, plies
  at z < 0 inside the blade); the web's mid-surface for the webs (``"mid"``);
- the TE panel: where it is cut into the skin (a TE gap below ``te_min_width``, the cut delta in nd) it
  replaces the skin strips [0, delta] and [1 - delta, 1] and takes the suction-side stack at
  nd = delta / 2, TE reinforcement included. On a flatback the panel spans the file's TE gap, which lies
  outside windIO's nd arc, so the file puts no layer there: ``te_panel_layers = "suction"`` (default)
  gives it the suction-side TE stack (TE reinforcement included), ``"skins"`` only the layers present at
  both corners (nd = 0+ and 1-: the skins that run from TE to TE). The 22-MW blade's flatback is up to
  1.7 m wide, and the reinforcement on it adds 1.45 t (+1.7 %) that the file's mass does not have; on
  the 15-MW blade (gaps up to 11 cm) the reinforcement there is worth 3 % of the first edgewise
  frequency, which the file's 6x6 supports (docs/windio.md). The webs take their own layers.

- ``te_filler`` (a material of the file, default ``"none"``): the trailing-edge filler that SONATA's
  windIO converter adds beyond 50 % span and the file's 6x6 contain (docs/windio.md, "The file's layup
  integrated over the file's section"), as one more ply, innermost, on the skin elements near the TE:
  its thickness is the filler's area under the element (analyses/windio_sections.te_filler_area: the
  cavity from the laminate's inner surface to the middle of the section within the filler's extent)
  over the element's width; a panel cut into the skin takes the area of the strips it replaces.

Materials: orthotropic (E, G, nu as [1, 2, 3], [12, 13, 23], [12, 13, 23]) become orthotropic plies
(E1, E2, G12, nu12 used by the thin-shell energy), isotropic ones isotropic plies.
"""
from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..element.quadrature import gauss_1d
from .laminate import Laminate, PlySpec
from .ply import Ply

SPAN_DIRECTION = (0.0, 0.0, 1.0)  # the blade-root frame's pitch axis: the fibre reference direction
THICKNESS_RULES = ("centre", "mean")
TE_PANEL_ND = 1e-9  # a flatback TE panel's stack: the layers at both TE corners, nd = 0+ and 1-


def windio_ply(m) -> Ply:
    """The Ply of a windio_blade.Material."""
    if m.orthotropic:
        return Ply(name=m.name, E1=float(m.E[0]), E2=float(m.E[1]), G12=float(m.G[0]), nu12=float(m.nu[0]),
                   rho=float(m.rho), E3=float(m.E[2]), G13=float(m.G[1]), G23=float(m.G[2]),
                   nu13=float(m.nu[1]), nu23=float(m.nu[2]))
    nu = float(m.nu[0])
    if not -1.0 < nu < 0.5:
        raise InputError(f"materials[{m.name!r}].nu = {nu} is outside the allowed range (-1, 0.5) of an "
                         "isotropic ply")
    return Ply.isotropic(float(m.E[0]), nu, float(m.rho), name=m.name)


def _span_thickness(layer, s0: float, s1: float, rule: str) -> float:
    if rule == "centre":
        return float(layer.thickness(0.5 * (s0 + s1)))
    x, w = gauss_1d(4)
    return float(np.sum(w * layer.thickness(s0 + (s1 - s0) * x)))


def element_laminates(mesh, bd, thickness_at: str = "mean") -> list[Laminate]:
    """One Laminate per element of a windIO mesh (see the module docstring).

    Raises
    ------
    InputError
        An element with no layer of non-zero thickness (the file leaves a hole in the shell there), or
        an unknown thickness rule.
    """
    if thickness_at not in THICKNESS_RULES:
        raise InputError(f"geometry.thickness_at = {thickness_at!r} is not one of {list(THICKNESS_RULES)}")
    info = mesh.info
    kp, part, s_el, nd_el = info["keypoints"], info["part"], info["element_s"], info["element_nd"]
    layers = {ly.name: ly for ly in bd.layers}
    web_names = info["part_names"][2:]
    filler = kp.opt.te_filler  # a material of the file or "none" (checked by windio_mesh)
    plies: dict = {}
    cache: dict = {}
    half = 0.5 * mesh.size[:, 1] / bd.length  # half the span extent of each element, in s
    out = []
    for e in range(mesh.n_elements):
        s, p = float(s_el[e]), int(part[e])
        s0, s1 = max(s - half[e], 0.0), min(s + half[e], 1.0)
        if p >= 2:
            web = web_names[p - 2]
            names = [ly.name for ly in bd.layers if ly.web == web]
            reference, where = "mid", f"web {web!r}"
        else:
            if p == 1:
                delta = kp.surface.te_cut(s, kp.te_width(s))
                # cut into the skin, the panel replaces the strips [0, delta] and [1 - delta, 1]
                if delta > 0.0 or kp.opt.te_panel_layers == "suction":
                    nd = max(0.5 * delta, TE_PANEL_ND)
                    names = kp.layers_at(s, nd)
                else:  # "skins" on a flatback between the file's TE points: the layers running TE to TE
                    nd = TE_PANEL_ND
                    other = set(kp.layers_at(s, 1.0 - TE_PANEL_ND))
                    names = [n for n in kp.layers_at(s, nd) if n in other]
            else:
                nd = float(nd_el[e])
                names = kp.layers_at(s, nd)
            reference, where = "outer", f"the shell at nd = {nd:.4f}"
        stack = []
        for name in names:
            ly = layers[name]
            t = _span_thickness(ly, s0, s1, thickness_at)
            if t > 0.0:
                stack.append((ly.material, round(t, 12), round(float(ly.fiber_orientation(s)), 9)))
        if filler != "none" and p <= 1:
            t = _filler_thickness(mesh, bd, e, s, p)
            if t > 1e-6:
                stack.append((filler, round(t, 9), 0.0))
        if not stack:
            raise InputError(f"element {e} ({where}, span s = {s:.4f}) has no layer of non-zero thickness "
                             "in the file: the blade's structure leaves a hole there")
        key = (reference, tuple(stack))
        lam = cache.get(key)
        if lam is None:
            specs = []
            for mat, t, ang in stack:
                if mat not in plies:
                    plies[mat] = windio_ply(bd.materials[mat])
                specs.append(PlySpec(plies[mat], t, ang))
            label = "+".join(sorted({m for m, _, _ in stack}))
            lam = Laminate(tuple(specs), name=f"{'web' if p >= 2 else 'shell'}:{label}", reference=reference,
                           ref_dir=SPAN_DIRECTION)
            cache[key] = lam
        out.append(lam)
    return out


def _filler_thickness(mesh, bd, e: int, s: float, part: int) -> float:
    """The TE filler's smeared thickness (m) on skin element ``e`` (part 0) or the TE panel (part 1) at
    its span centre s (module docstring)."""
    from ..analyses.windio_sections import TE_FILLER_ND, TE_FILLER_SPAN, te_filler_area

    if s <= TE_FILLER_SPAN:
        return 0.0
    info = mesh.info
    kp, surface = info["keypoints"], info["surface"]
    width_nd = float(surface.chord(s)) * surface.curve(s).arc_length
    if part == 1:
        delta = kp.surface.te_cut(s, kp.te_width(s))
        if delta <= 0.0:
            return 0.0
        area = te_filler_area(bd, s, 0.0, delta, surface) + te_filler_area(bd, s, 1.0 - delta, 1.0, surface)
        panel = float(np.hypot(*np.subtract(*surface.curve(s).points([delta, 1.0 - delta])))) * float(surface.chord(s))
        return area / max(panel, 1e-12)
    nd = float(info["element_nd"][e])
    cols = np.sort(kp.columns(s))
    nd0, nd1 = float(cols[cols <= nd + 1e-12].max()), float(cols[cols >= nd - 1e-12].min())
    # the element's interval, not its centre, against the filler zone: an element centred beyond
    # TE_FILLER_ND can still reach into it (half the outboard filler was lost that way)
    if nd1 - nd0 <= 0.0 or (nd0 >= TE_FILLER_ND and nd1 <= 1.0 - TE_FILLER_ND):
        return 0.0
    return te_filler_area(bd, s, nd0, nd1, surface) / ((nd1 - nd0) * width_nd)


def element_areas(mesh, gauss: int = 4) -> np.ndarray:
    """(n_elem,) reference area of each element, m^2 (Gauss rule on |r_x x r_y|)."""
    from ..element.shape import shape_functions

    x, w = gauss_1d(gauss)
    ec = mesh.element_coordinates().reshape(mesh.n_elements, 12, 3)
    out = np.zeros(mesh.n_elements)
    X, Y = np.meshgrid(x, x, indexing="ij")
    W = np.outer(w, w).ravel()
    for e in range(mesh.n_elements):
        a, b = mesh.size[e]
        rx = shape_functions(X.ravel() * a, Y.ravel() * b, a, b, dx=1) @ ec[e]
        ry = shape_functions(X.ravel() * a, Y.ravel() * b, a, b, dy=1) @ ec[e]
        out[e] = a * b * np.sum(W * np.linalg.norm(np.cross(rx, ry), axis=1))
    return out


def element_curvatures(mesh) -> np.ndarray:
    """(n_elem,) curvature of the section around the blade at each skin element's centre, 1/m (positive
    where the surface is convex seen from outside); 0 on the TE panel and the webs (flat)."""
    info = mesh.info
    surface, part = info["surface"], info["part"]
    out = np.zeros(mesh.n_elements)
    for e in np.nonzero(part == 0)[0]:
        s, nd = float(info["element_s"][e]), float(info["element_nd"][e])
        cv = surface.curve(s)
        x1, y1 = float(cv.x(nd, 1)), float(cv.y(nd, 1))
        x2, y2 = float(cv.x(nd, 2)), float(cv.y(nd, 2))
        out[e] = (x1 * y2 - y1 * x2) / (x1 * x1 + y1 * y1) ** 1.5 / float(surface.chord(s))
    return out


def curved_section_arrays(laminates: list, curvature: np.ndarray) -> dict:
    """A, B, D (n_elem, 3, 3) and areal density (n_elem,) with the plies' area at depth z scaled by
    (1 + kappa z) (kappa: the section's curvature around the blade, z along the outward normal; the
    first-order thick-shell correction: plies inside a convex outer mould line are shorter around the
    section than the reference surface):

        (A, B, D) = sum_k Qbar_k int_k (1, z, z^2) (1 + kappa z) dz,   rho_A = sum_k rho_k int_k (1 + kappa z) dz

    kappa = 0 gives the flat-laminate values of laminate.py. |kappa| is limited to 1 / h (h the laminate's
    thickness): where the laminate is thicker than the section's radius of curvature (the leading edge near
    the tip) it fills the inside and the factor would turn negative."""
    n = len(laminates)
    A, B, D = np.zeros((n, 3, 3)), np.zeros((n, 3, 3)), np.zeros((n, 3, 3))
    rho = np.zeros(n)
    for e, (lam, k) in enumerate(zip(laminates, curvature)):
        k = float(np.clip(k, -1.0 / lam.thickness, 1.0 / lam.thickness))
        for p, (z0, z1) in zip(lam.plies, lam.z_ranges()):
            d = [(z1 ** m - z0 ** m) / m for m in range(1, 5)]  # int z^(m-1) dz
            Q = p.material.Qbar(p.angle_deg)
            A[e] += Q * (d[0] + k * d[1])
            B[e] += Q * (d[1] + k * d[2])
            D[e] += Q * (d[2] + k * d[3])
            rho[e] += p.material.rho * (d[0] + k * d[1])
    return {"A": A, "B": B, "D": D, "areal_density": rho}


def windio_skin(mesh, bd, thickness_at: str = "mean", curvature: bool = True):
    """The LaminatedSkin (materials/skin.py) of a windIO mesh: the file's layups per element, with the
    curvature-corrected A, B, D and areal density (``curved_section_arrays``) unless ``curvature`` is
    False (the flat-laminate values about the outer mould line)."""
    from .skin import LaminatedSkin

    lams = element_laminates(mesh, bd, thickness_at)
    skin = LaminatedSkin(mesh, lams)
    if curvature:
        skin.data.update(curved_section_arrays(lams, element_curvatures(mesh)))
    return skin
