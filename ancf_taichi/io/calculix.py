"""CalculiX (Abaqus-format) decks of a case, and readers of the ``.dat`` and ``.frd`` files ``ccx`` writes.

The independent reference for the ANCF blade is a conventional shell model of the *same* mid-surface:

1. **Surface.** Every ANCF element is sampled on its (S + 1) x (S + 1) local grid with
   :func:`ancf_taichi.io.vtk.sample_surface` (the reference surface r = S(x, y) e0, Eq. 15), S = s for
   4-node shells and S = 2 s for 8-node ones (the odd grid lines give the mid-side nodes), so every
   ANCF element becomes s x s shell elements (windIO blades get a mesh of the windIO surface at the
   ANCF nodes instead, :mod:`.calculix_windio`: the sampled ANCF surface folds there in places)::

        ANCF element (s = 2), S8R          grid point (i, j), i along x, j along y
        o---o---o---o---o                  corner nodes: i, j even
        |       |       |                  mid-side nodes: i + j odd
        o   x   o   x   o   x: (odd, odd), the 9th point of each 3 x 3 block, not used
        |       |       |
        o---o---o---o---o   S8R node order 1-4 corners counter-clockwise (normal r_x x r_y, outward),
                            5-8 mid-sides of edges 1-2, 2-3, 3-4, 4-1

2. **Conforming mesh.** Sample points closer than ``tolerance`` (default 1e-7 of the model size) are
   merged into one node when their ANCF elements are connected: they share a node or are joined by a
   tie (``mesh.ties``: the leading and trailing edges of joined skins). Coincident points of elements
   that the ANCF model keeps apart (``skins = "open"``) stay separate nodes.

3. **Clamp.** CalculiX expands shells into one layer of bricks (S8R -> C3D20R, S4 -> C3D8I). A
   translational boundary condition on a shell node acts on the mean of its expanded nodes, so a row of
   such nodes is a *hinge*; rotational conditions turn the nodes into "knots" (rigid bodies with mean
   rotation constraints), reported to disturb the reaction output. So the root is clamped by holding
   the translations of the root nodes *and* of a short collar strip continued beyond the root (width
   ``collar`` x the first shell element's width, ``COLLAR_STIFFNESS`` times stiffer): the bent strip
   between two held rows supplies the moment. The strip lies outside the blade, so the span is not
   shortened; it carries no gravity.

4. **Loads.** Gravity as ``*DLOAD ... GRAV`` on the blade elements; the aerodynamic line load of
   :mod:`ancf_taichi.loads.aero` (paper Eqs 38, 39) as consistent nodal forces of the shell elements
   that the load line crosses, int N^T f dy with the same per-unit-span force f(y) as the ANCF load;
   point loads at the shell node nearest the named point; plate edge loads spread consistently along
   the edge nodes.

5. **Steps**, one deck per analysis: linear static (``*STATIC``, no NLGEOM), nonlinear static
   (``*STEP, NLGEOM``; one step per load level, each continuing from the last), ``*FREQUENCY`` and
   nonlinear ``*DYNAMIC`` (NLGEOM, HHT alpha, loads applied suddenly at t = 0).

Element choice: **S8R** (default). In CalculiX 2.20 an S4R becomes one C3D8R brick through the thickness
whose hourglass modes are not controlled in bending: a 40 x 4 S4R cantilever strip deflects 10 times
the beam value and worse on refining. The S8R (C3D20R) is CalculiX's recommended shell; it reproduces
P L^3 / (3 E I) within 2 % on a 20 x 2 strip. ``S4`` (C3D8I, incompatible modes) is also written, for
comparison.

Known traps kept in view (docs/validation.md): nodes where the skins meet at an angle (a sharp
trailing edge) get several normals and become knots, i.e. rigid joints (the ANCF trailing-edge tie
holds r and r_y only: a hinge about the edge); the consistent gravity load that falls on held nodes is
left out of the reaction forces ccx reports (``ShellModel.applied_load`` keeps the full resultant);
ccx has no arc-length method, so a static run stops at a limit point.

The module is split by idea: :mod:`.calculix_mesh` (the shell mesh of an ANCF surface),
:mod:`.calculix_deck` (loads, steps, composite sections, the ``.inp`` text), :mod:`.calculix_results`
(running ccx, reading ``.dat`` and ``.frd``) and :mod:`.calculix_windio` (the shell mesh of a windIO
blade); their names are re-exported here.
"""
from .calculix_deck import *  # noqa: F401,F403
from .calculix_deck import _fmt, _id_lines, _material_lines  # noqa: F401
from .calculix_mesh import *  # noqa: F401,F403
from .calculix_mesh import _edge_paths, _gauss_2d, _grid_gradients, _node_classes, _shell_shape  # noqa: F401
from .calculix_results import *  # noqa: F401,F403
