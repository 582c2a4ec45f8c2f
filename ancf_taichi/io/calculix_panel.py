"""CalculiX deck of the cylindrical panel of ``geometry/panel.py`` with shear-diaphragm edges: the
independent FE model of the curved-shell verification (docs/verification.md Sec. 1.4).

The shell mesh is CalculiX's own: ``nx`` by ``ny`` S8R (or S4) shells with their nodes on the exact
cylinder (not sampled from the ANCF interpolation). Edge conditions as in ``geometry/panel.py``: on the
curved edges the global y and z translations are held; the straight edges' nodes carry a cylindrical
``*TRANSFORM`` about the x axis (local 1 radial, 2 circumferential, 3 axial) and hold local 1 and 3;
the four corners hold all three translations; no rotation is held. The section is a composite one with
the laminate's plies (the isotropic shorthand is a one-ply laminate): one orientation per element with
local x along the panel axis (the plies' fibre reference, as on the ANCF side) and local y along the
circumferential tangent, plies in reverse order and OFFSET = 0.5 - z_top / h, as the blade decks write
them (``calculix_deck.laminate_section_lines``).
"""
from __future__ import annotations

import math

from .calculix_deck import _fmt, _id_lines, laminate_section_lines, ply_materials

PANEL_ELEMENTS = ("S8R", "S4")


def panel_deck(length: float, radius: float, angle: float, nx: int, ny: int, laminate, *, n_modes: int = 10,
               element: str = "S8R", transverse_shear: str = "file") -> str:
    """The ``.inp`` text of a ``*FREQUENCY`` step with ``n_modes`` modes. ``laminate``: a
    materials.Laminate whose fibre reference is the panel axis, or one per element (element
    ``i * ny + j`` is the i-th along the axis and the j-th around, as in ``geometry/panel.py``);
    ``transverse_shear`` as in ``calculix_deck._material_lines``."""
    if element not in PANEL_ELEMENTS:
        raise ValueError(f"element = {element!r}; allowed {list(PANEL_ELEMENTS)}")
    laminates = list(laminate) if isinstance(laminate, (list, tuple)) else [laminate] * (nx * ny)
    if len(laminates) != nx * ny:
        raise ValueError(f"{len(laminates)} laminates for {nx * ny} elements")
    gx, gy = 2 * nx, 2 * ny
    ids: dict = {}
    lines = ["*HEADING", f"cylindrical panel, shear diaphragms: L = {length:g}, R = {radius:g}, "
             f"angle = {angle:g} rad, {nx} x {ny} {element}", "*NODE, NSET=NALL"]
    for i in range(gx + 1):
        for j in range(gy + 1):
            if (element == "S8R" and i % 2 and j % 2) or (element == "S4" and (i % 2 or j % 2)):
                continue  # S8R has no centre node; S4 only the corners
            ids[i, j] = len(ids) + 1
            t = -angle / 2 + angle * j / gy
            lines.append(f"{ids[i, j]}, {_fmt(length * i / gx)}, {_fmt(radius * math.sin(t))}, "
                         f"{_fmt(radius * math.cos(t))}")
    lines.append(f"*ELEMENT, TYPE={element}, ELSET=PANEL")
    for a in range(nx):
        for c in range(ny):
            i, j = 2 * a, 2 * c
            nodes = [ids[i, j], ids[i + 2, j], ids[i + 2, j + 2], ids[i, j + 2]]  # normal radially outward
            if element == "S8R":
                nodes += [ids[i + 1, j], ids[i + 2, j + 1], ids[i + 1, j + 2], ids[i, j + 1]]
            lines.append(f"{a * ny + c + 1}, " + ", ".join(map(str, nodes)))
    sets = {"CURVED": [n for (i, j), n in ids.items() if i in (0, gx) and j not in (0, gy)],
            "STRAIGHT": [n for (i, j), n in ids.items() if j in (0, gy) and i not in (0, gx)],
            "CORNERS": [n for (i, j), n in ids.items() if i in (0, gx) and j in (0, gy)]}
    for name, members in sets.items():
        lines += [f"*NSET, NSET={name}"] + _id_lines(sorted(n - 1 for n in members))  # 0-based in
    lines += ["*TRANSFORM, NSET=STRAIGHT, TYPE=C", "0., 0., 0., 1., 0., 0.",
              "*BOUNDARY", "CURVED, 2, 3", "STRAIGHT, 1, 1", "STRAIGHT, 3, 3", "CORNERS, 1, 3"]
    plies, mat_id = ply_materials(laminates, transverse_shear)
    lines += plies
    for a in range(nx):
        for c in range(ny):
            lam = laminates[a * ny + c]
            t = -angle / 2 + angle * (c + 0.5) / ny  # the laminate frame: the axis and the arc's tangent
            lines += laminate_section_lines(a * ny + c + 1, lam, (1.0, 0.0, 0.0), (0.0, math.cos(t), -math.sin(t)),
                                            0.5 - lam.z_reference / lam.thickness, mat_id)
    lines += ["*STEP", "*FREQUENCY", f"{int(n_modes)}", "*END STEP"]
    return "\n".join(lines) + "\n"
