"""A blade read from a windIO turbine file (IEA Wind Task 37's ontology), pure numpy.

The file is read and checked by the ``windio`` package itself (``windIO.load_yaml`` and
``windIO.validate(data, "turbine/turbine_schema")``, the package's JSON schema with additional properties
forbidden): there is no hand-written YAML reader here. :func:`load_turbine` takes a path or the name of a
turbine shipped with windio (``"IEA-15-240-RWT"``, ``"IEA-22-280-RWT"``); :func:`blade_description`
turns ``components.blade`` with the file's ``airfoils`` and ``materials`` into a
:class:`BladeDescription`.

Conventions of the file (windIO 2.0, the schema's own descriptions):

- every distributed quantity is a pair ``grid``, ``values``; ``grid`` is the non-dimensional position along
  the (curved) reference axis, 0 at the root, 1 at the tip;
- the reference axis is in the blade-root frame: z along the pitch axis, x towards the suction side
  (prebend is negative x), y towards the trailing edge (sweep is positive y), metres;
- twist in degrees (the schema's ``angle`` unit), positive towards the root;
- arc positions ``nd_arc`` run around the section from the suction-side trailing edge (0) over the leading
  edge to the pressure-side trailing edge (1);
- ``elastic_properties`` holds the sectional 6x6 stiffness matrix (21 entries K11..K66) and the inertia
  data (mass per length, centre of mass, mass moments) in the section frame that turns with the twist:
  x to the suction side, y to the trailing edge, z along the span: K44 is the edgewise, K55 the flapwise
  bending stiffness (the schema's prose says the reverse; the IEA files' numbers follow this frame, see
  ancf_taichi/analyses/beam_reference.py).
"""
from __future__ import annotations

import copy
import functools
import logging
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import InputError

log = logging.getLogger(__name__)

SCHEMA = "turbine/turbine_schema"
STIFFNESS_KEYS = tuple(f"K{i}{j}" for i in range(1, 7) for j in range(i, 7))


# --------------------------------------------------------------------------------------------- loading

def _windio():
    try:
        import windIO
    except ImportError as exc:  # pragma: no cover - exercised only without the extra
        raise InputError(
            "geometry.kind = 'windio' needs the windio package: pip install 'ancf_taichi[windio]'"
            f" ({exc})") from None
    return windIO


def shipped_turbines() -> dict[str, Path]:
    """The turbine files shipped with the windio package, name (file stem) to path."""
    windIO = _windio()
    folder = Path(windIO.turbine_ex.__file__).parent
    return {p.stem: p for p in sorted(folder.glob("*.yaml"))}


def resolve_turbine_file(file_or_name) -> Path:
    """The path of a windIO turbine file given as a path or as the name of one shipped with windio.

    Raises
    ------
    InputError
        Neither an existing file nor a shipped turbine's name (one line naming both).
    """
    if not isinstance(file_or_name, (str, os.PathLike)):
        raise InputError(f"geometry.file = {file_or_name!r} must be a path or a windio turbine name")
    path = Path(file_or_name).expanduser()
    if path.is_file():
        return path
    shipped = shipped_turbines()
    name = path.name[:-5] if path.name.endswith(".yaml") else path.name
    if str(file_or_name) in shipped or (path.parent == Path(".") and name in shipped):
        return shipped[name]
    if path.exists():
        raise InputError(f"geometry.file = '{file_or_name}' is not a file")
    raise InputError(f"geometry.file = '{file_or_name}' does not exist and is not one of the turbines "
                     f"shipped with windio {sorted(shipped)}")


def _one_line(message: str) -> str:
    """windio's multi-line validation report as one line: the first error's path and message, the count."""
    lines = [ln.strip() for ln in str(message).splitlines() if ln.strip()]
    errors = [ln for ln in lines if ln.startswith("Error ")]
    if not errors:
        return " ".join(lines)
    first = errors[0].split(":", 1)[1].strip()
    more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
    return first + more


@functools.lru_cache(maxsize=4)
def _load_validated(path: str, mtime_ns: int, size: int) -> dict:
    windIO = _windio()
    import jsonschema
    try:
        data = windIO.load_yaml(path)
    except Exception as exc:  # ruamel's parser errors, an !include that fails, a file that is not text
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise InputError(f"geometry.file = '{path}' is not a readable windIO YAML file: {first}") from None
    if not isinstance(data, dict):
        raise InputError(f"geometry.file = '{path}' does not hold a windIO turbine (a mapping at the top)")
    try:
        windIO.validate(data, SCHEMA)
    except jsonschema.exceptions.ValidationError as exc:
        raise InputError(f"geometry.file = '{path}' fails the windIO schema {SCHEMA}: "
                         f"{_one_line(exc.message)}") from None
    return data


def load_turbine(file_or_name) -> dict:
    """Read and validate a windIO turbine file with windio's own loader and schema.

    Parameters
    ----------
    file_or_name : str or os.PathLike
        A path to a windIO turbine YAML file, or the name of a turbine shipped with windio
        (``"IEA-15-240-RWT"``, ``"IEA-22-280-RWT"``, ...).

    Returns
    -------
    dict
        The validated file (a fresh copy; validation of the same unchanged file is done once per process).

    Raises
    ------
    InputError
        A missing file, one that is not YAML, or one that fails the schema (windio's message and the
        field's path, on one line).
    """
    path = resolve_turbine_file(file_or_name)
    st = path.stat()
    return copy.deepcopy(_load_validated(str(path.resolve()), st.st_mtime_ns, st.st_size))


# ----------------------------------------------------------------------------------------- description

@dataclass(frozen=True)
class Distribution:
    """A quantity along the span: ``values`` at the non-dimensional span positions ``grid`` (0 root, 1 tip).

    Calling it interpolates linearly; beyond the ends it keeps the end values, or takes ``outside`` where
    that is given (a layer's thickness: zero outside its grid, see :class:`Layer`). ``None`` values (a 2-D
    chord-wise grid) are not supported here.
    """

    grid: np.ndarray
    values: np.ndarray
    outside: float | None = None

    def __call__(self, s):
        if self.outside is None:
            return np.interp(s, self.grid, self.values)
        return np.interp(s, self.grid, self.values, left=self.outside, right=self.outside)

    @classmethod
    def from_file(cls, entry: dict, where: str, outside: float | None = None) -> "Distribution":
        grid = np.asarray(entry["grid"], dtype=float)
        values = np.asarray(entry["values"], dtype=float)
        if grid.ndim != 1 or values.shape != grid.shape:
            raise InputError(f"{where}: grid and values must be lists of the same length "
                             f"(got {grid.shape} and {values.shape})")
        if np.any(np.diff(grid) < 0):
            raise InputError(f"{where}.grid must be increasing")
        return cls(grid, values, outside)


@dataclass(frozen=True)
class Airfoil:
    """A named airfoil of the file: closed coordinates in chord units (from the TE over the suction side,
    around the LE and back along the pressure side), its relative thickness and where along the span the
    blade uses it (``spanwise_position``, non-dimensional)."""

    name: str
    x: np.ndarray
    y: np.ndarray
    rthick: float
    spanwise_position: float


@dataclass(frozen=True)
class Material:
    """A material of the file: orthotropic (``orth = 1``: E, G, nu per axis 1, 2, 3; 1 the fibre) or
    isotropic (the scalars repeated). Pa, kg/m^3."""

    name: str
    orthotropic: bool
    E: np.ndarray
    G: np.ndarray
    nu: np.ndarray
    rho: float


@dataclass(frozen=True)
class Layer:
    """A layer of the shell or of a web: its material, its extent around the section as non-dimensional arc
    positions along the span (``start_nd_arc``, ``end_nd_arc``; resolved through the anchors; ``None``
    where the file defines the anchor only parametrically), thickness (m) and fibre orientation (deg)
    along the span. A layer exists only over its thickness grid: its thickness is zero outside it (the
    22-MW file's spar caps start at s = 0.05 with 47 mm; held constant to the root they would add 3.5 %
    to the blade's mass, and the file's own mass per length at the root, 3,619 kg/m, is that of the
    shell without them, docs/windio.md). ``web`` names the web a web layer belongs to (arc positions then run across the web)."""

    name: str
    material: str
    thickness: Distribution
    fiber_orientation: Distribution
    start_nd_arc: Distribution | None
    end_nd_arc: Distribution | None
    start_anchor: str
    end_anchor: str
    web: str | None = None


@dataclass(frozen=True)
class Web:
    """A shear web: where it meets the shell (arc positions of its two attachments along the span, the
    span range where it exists is their grid's range)."""

    name: str
    start_nd_arc: Distribution | None
    end_nd_arc: Distribution | None

    @property
    def span_range(self) -> tuple[float, float]:
        d = self.start_nd_arc if self.start_nd_arc is not None else self.end_nd_arc
        return (float(d.grid[0]), float(d.grid[-1])) if d is not None else (0.0, 1.0)


@dataclass(frozen=True)
class ElasticProperties:
    """Sectional beam properties of the file (``elastic_properties``), in the twisted section frame
    (x to the suction side, y to the TE, z along the span), about the reference axis.

    ``stiffness[i]`` is the symmetric 6x6 matrix at ``stiffness_grid[i]`` (order: shear x, shear y, axial,
    bending about x (edgewise), bending about y (flapwise), torsion; N, N m, N m^2); the inertia block gives mass
    per length (kg/m), centre-of-mass offsets (m) and mass moments of inertia per length (kg m).
    """

    stiffness_grid: np.ndarray
    stiffness: np.ndarray
    inertia_grid: np.ndarray
    mass: np.ndarray
    cm_x: np.ndarray
    cm_y: np.ndarray
    i_edge: np.ndarray
    i_flap: np.ndarray
    i_plr: np.ndarray
    i_cp: np.ndarray


@dataclass(frozen=True)
class BladeDescription:
    """What a windIO file says about one blade, in SI units, not yet meshed.

    ``reference_axis`` is (n, 3) on ``span_grid`` in the root frame (x to the suction side: prebend;
    y to the TE: sweep; z along the pitch axis); ``arc_length`` the distance along it (m), ``length`` its
    total. ``twist`` is in degrees as the file has it (positive towards the root). ``section_offset_y``
    is the distance along the chord from the reference axis to the leading edge (the pitch axis position),
    ``section_offset_x`` the chord-normal shift (zero if the file has none).
    """

    turbine: str
    source: str
    span_grid: np.ndarray
    reference_axis: np.ndarray
    arc_length: np.ndarray
    chord: Distribution
    twist: Distribution
    section_offset_y: Distribution
    section_offset_x: Distribution
    rthick: Distribution
    airfoils: list[Airfoil]
    layers: list[Layer]
    webs: list[Web]
    materials: dict[str, Material]
    elastic: ElasticProperties | None = None
    notes: list[str] = field(default_factory=list)

    @property
    def length(self) -> float:
        """Length of the blade along its reference axis, m."""
        return float(self.arc_length[-1])

    def twist_rad(self, s):
        """Twist at span positions ``s`` in radians."""
        return np.radians(self.twist(s))


def _material(entry: dict) -> Material:
    name = entry["name"]
    orth = bool(entry.get("orth", 0))

    def triple(key, default=None):
        v = entry.get(key, default)
        if v is None:
            return None
        a = np.atleast_1d(np.asarray(v, dtype=float))
        return np.repeat(a, 3) if a.size == 1 else a[:3]

    E = triple("E")
    nu = triple("nu", 0.0)
    if E is None:
        raise InputError(f"materials[{name!r}].E is missing")
    G = triple("G")
    if G is None or (not orth and np.all(G == 0)):
        G = E / (2.0 * (1.0 + nu))
    rho = entry.get("rho")
    if rho is None:
        raise InputError(f"materials[{name!r}].rho is missing")
    return Material(name, orth, E, G, nu, float(rho))


def _resolve_arc(ref, anchors: dict, where: str, depth: int = 0) -> tuple[Distribution | None, str]:
    """An arc position given directly (grid, values) or through an anchor reference (possibly chained)."""
    if depth > 20:
        raise InputError(f"{where}: anchor references form a loop")
    if "grid" in ref and "values" in ref:
        return Distribution.from_file(ref, where), ""
    a = ref["anchor"]
    name, handle = a["name"], a["handle"]
    if name not in anchors:
        raise InputError(f"{where}.anchor.name = {name!r} is not an anchor of the blade "
                         f"(anchors: {sorted(anchors)})")
    target = anchors[name].get(handle)
    if target is None:
        return None, name  # defined only parametrically (offset_arc, plane_intersection, midpoint)
    d, _ = _resolve_arc(target, anchors, f"anchors[{name!r}].{handle}", depth + 1)
    return d, name


def blade_description(turbine: dict, source: str = "", require_structure: bool = True) -> BladeDescription:
    """Extract the blade of a validated windIO turbine (see :func:`load_turbine`).

    Raises
    ------
    InputError
        The file has no blade, the blade has no internal structure (no ``structure.layers``), a layer names
        a material the file does not define, or an airfoil the blade uses has no coordinates.
    """
    name = turbine.get("name", "?")
    where = f"geometry.file = '{source or name}'"
    blade = turbine.get("components", {}).get("blade")
    if blade is None:
        raise InputError(f"{where} has no components.blade")
    structure = blade.get("structure") or {}
    if not structure.get("layers") and require_structure:
        raise InputError(f"{where}: components.blade.structure has no layers: the blade has no internal "
                         "structure to build composite shells from (geometry.isotropic_fallback = true "
                         "builds an isotropic shell of [material] instead)")

    # reference axis on the union of its three grids
    ra = blade["reference_axis"]
    axis = {k: Distribution.from_file(ra[k], f"components.blade.reference_axis.{k}") for k in "xyz"}
    grid = np.unique(np.concatenate([axis[k].grid for k in "xyz"]))
    xyz = np.column_stack([axis[k](grid) for k in "xyz"])
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xyz, axis=0), axis=1))])

    shape = blade["outer_shape"]

    def dist(key, default=None):
        if key not in shape:
            return default
        return Distribution.from_file(shape[key], f"components.blade.outer_shape.{key}")

    # airfoils used along the span, with their coordinates from the top-level database
    database = {a["name"]: a for a in turbine.get("airfoils", [])}
    airfoils = []
    for i, entry in enumerate(shape["airfoils"]):
        af = database.get(entry["name"])
        if af is None or "coordinates" not in af:
            raise InputError(f"components.blade.outer_shape.airfoils[{i}].name = {entry['name']!r} has no "
                             "coordinates in the file's airfoils")
        airfoils.append(Airfoil(entry["name"], np.asarray(af["coordinates"]["x"], float),
                                np.asarray(af["coordinates"]["y"], float), float(af.get("rthick", np.nan)),
                                float(entry.get("spanwise_position", np.nan))))

    materials = {m["name"]: _material(m) for m in turbine.get("materials", [])}
    anchors = {a["name"]: a for a in structure.get("anchors", [])}
    notes = []

    webs, web_anchors = [], {}
    for w in structure.get("webs", []):
        local = {**anchors, **{a["name"]: a for a in w.get("anchors", [])}}
        web_anchors[w["name"]] = local
        s, _ = _resolve_arc(w["start_nd_arc"], local, f"webs[{w['name']!r}].start_nd_arc")
        e, _ = _resolve_arc(w["end_nd_arc"], local, f"webs[{w['name']!r}].end_nd_arc")
        webs.append(Web(w["name"], s, e))

    layers = []
    for i, ly in enumerate(structure.get("layers") or []):
        lw = f"components.blade.structure.layers[{i}]"
        if ly["material"] not in materials:
            raise InputError(f"{lw}.material = {ly['material']!r} is not defined in the file's materials "
                             f"{sorted(materials)}")
        local = web_anchors.get(ly.get("web"), anchors)
        s, sa = _resolve_arc(ly["start_nd_arc"], local, f"{lw}.start_nd_arc")
        e, ea = _resolve_arc(ly["end_nd_arc"], local, f"{lw}.end_nd_arc")
        if s is None or e is None:
            notes.append(f"layer {ly['name']!r}: an anchor is defined only parametrically; arc left unresolved")
        thick = ly["thickness"]
        if thick["grid"] and isinstance(thick["grid"][0], list):
            raise InputError(f"{lw}.thickness: a 2-D (span and chord) thickness grid is not supported yet")
        fo = ly.get("fiber_orientation", {"grid": [0.0, 1.0], "values": [0.0, 0.0]})
        layers.append(Layer(ly["name"], ly["material"], Distribution.from_file(thick, f"{lw}.thickness", outside=0.0),
                            Distribution.from_file(fo, f"{lw}.fiber_orientation"), s, e, sa, ea, ly.get("web")))

    ep = structure.get("elastic_properties") or blade.get("elastic_properties")
    elastic = _elastic(ep) if ep else None
    if elastic is None:
        notes.append("no elastic_properties: no sectional 6x6 matrices to cross-check against")

    for note in notes:
        log.info("%s: %s", source or name, note)
    zero = Distribution(np.array([0.0, 1.0]), np.zeros(2))
    return BladeDescription(
        turbine=name, source=source, span_grid=grid, reference_axis=xyz, arc_length=arc,
        chord=dist("chord"), twist=dist("twist"), section_offset_y=dist("section_offset_y"),
        section_offset_x=dist("section_offset_x", zero), rthick=dist("rthick"), airfoils=airfoils,
        layers=layers, webs=webs, materials=materials, elastic=elastic, notes=notes)


def _elastic(ep: dict) -> ElasticProperties:
    K = ep["stiffness_matrix"]
    kg = np.asarray(K["grid"], float)
    n = kg.size
    mat = np.zeros((n, 6, 6))
    for key in STIFFNESS_KEYS:
        i, j = int(key[1]) - 1, int(key[2]) - 1
        v = np.asarray(K.get(key, np.zeros(n)), float)
        if v.size != n:
            if np.all(v == 0):
                v = np.zeros(n)
            else:
                raise InputError(f"elastic_properties.stiffness_matrix.{key} has {v.size} values for "
                                 f"{n} grid points")
        mat[:, i, j] = mat[:, j, i] = v
    inertia = ep["inertia_matrix"]
    ig = np.asarray(inertia["grid"], float)

    def col(key):
        v = np.asarray(inertia.get(key, np.zeros(ig.size)), float)
        return v if v.size == ig.size else np.zeros(ig.size)

    return ElasticProperties(kg, mat, ig, col("mass"), col("cm_x"), col("cm_y"), col("i_edge"),
                             col("i_flap"), col("i_plr"), col("i_cp"))


def load_blade(file_or_name, require_structure: bool = True) -> BladeDescription:
    """:func:`load_turbine` then :func:`blade_description`."""
    path = resolve_turbine_file(file_or_name)
    return blade_description(load_turbine(path), str(file_or_name), require_structure)
