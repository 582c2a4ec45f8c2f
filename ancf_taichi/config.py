"""Case files: a TOML document mapped onto validated dataclasses.

A case has the sections ``[geometry]``, ``[material]``, ``[loads]``, ``[solver]``, ``[output]`` and
``[runtime]``. Every value is checked on load; an unknown key is an error with a suggestion. The full list
of keys, their units and defaults is in the README ("Case files").
"""
from __future__ import annotations

import dataclasses
import difflib
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .errors import (
    InputError,
    check_choice,
    check_finite,
    check_int,
    check_positive,
    check_range,
    check_vector,
)

SECTION_MODELS = ("paper2", "paper6", "fit")
SKINS = ("joined", "open")
TRAILING_EDGES = ("closed", "open")
PLATE_EDGES = ("x_min", "x_max", "y_min", "y_max")
WINDIO_EDGES = ("le",)  # a windIO blade's skin node column nearest the LE, root to tip (geometry/windio_mesh.py)
#: range of the lengths chord, span, plate sides and thickness, m: a micrometre to a thousand kilometres
#: spans any structure this code is for; lengths near 1e308 overflow in the geometry (chord = 1e308 ended
#: in a scipy traceback before this bound) and near 1e-300 underflow (a degenerate reference surface)
MIN_LENGTH, MAX_LENGTH = 1.0e-6, 1.0e6
#: largest mesh accepted, elements: the model keeps per-element Gauss-point tables of a few kB each, so a
#: million elements already needs gigabytes; above it (a plate of nx = ny = 1e5) numpy gave up with a
#: MemoryError traceback
MAX_ELEMENTS = 1_000_000
#: largest number of output times of a transient run (t_end / dt_output): every output keeps the nodal
#: coordinates in memory for states.npz (dt_output = 1e-12 asked numpy for 14.6 TiB)
MAX_OUTPUTS = 1_000_000


def _reject_unknown(section: str, data: dict, allowed) -> None:
    allowed = list(allowed)
    for key in data:
        if key not in allowed:
            hint = difflib.get_close_matches(key, allowed, n=1) or [
                a for a in allowed if key.startswith(a) or a.startswith(key)][:1]
            extra = f"; did you mean {hint[0]!r}?" if hint else f"; allowed keys: {allowed}"
            raise InputError(f"unknown key {section}.{key}{extra}")


def _fields(cls) -> list[str]:
    return [f.name for f in dataclasses.fields(cls)]


def _table(name: str, value) -> dict:
    """``value`` when it is a TOML table, else an InputError naming ``name``."""
    if not isinstance(value, dict):
        raise InputError(f"{name} = {value!r} must be a table ([{name}] or {name}.KEY = VALUE)")
    return value


def _set_int(obj, attr: str, name: str, lo=None, hi=None) -> None:
    """Validate the integer field ``attr`` and store it as an int (TOML 4.0 is accepted as 4)."""
    object.__setattr__(obj, attr, check_int(name, getattr(obj, attr), lo, hi))


def _check_length(name: str, value) -> float:
    return check_range(name, value, MIN_LENGTH, MAX_LENGTH)


@dataclass(frozen=True)
class GeometryConfig:
    """Blade (NACA section, span, taper, twist) or flat plate.

    Lengths in m, angles in degrees.
    """

    kind: str = "blade"
    # blade
    naca: str = "4412"
    chord: float = 2.0
    span: float = 10.0
    taper_deg: float = 0.0
    twist_deg: float = 25.0
    sections: int = 1
    section_model: str = "paper6"
    elements_per_skin: int = 3
    skins: str = "joined"
    trailing_edge: str = "closed"
    reduced_order: bool = False
    # "full": r, r_x, r_y held (the paper's); "rotation": the Kirchhoff clamp (r, the along-edge gradient
    # and the normal slope held); None: resolved by root_clamp_of (rotation for blades, full otherwise)
    root_clamp: str | None = None
    # junctions where plates meet at an angle (sharp trailing edge of joined skins): "bonded" (the angle
    # kept, element/junction.py) or "hinged" (the ties alone); None: bonded wherever there are any
    junction: str | None = None
    junction_beta: float | None = None  # k = beta max(D / h) of a bonded junction; None: the default of
    # element/junction.py (DEFAULT_BETA, chosen in docs/theory.md)
    # plate
    length: float = 1.0
    width: float = 1.0
    nx: int = 4
    ny: int = 1
    origin: tuple = (0.0, 0.0, 0.0)
    rotation_deg: tuple = (0.0, 0.0, 0.0)
    clamp: str = "x_min"
    # composite skins (materials/): one layup for every element and/or layups by skin, chord and span
    layup: str | None = None
    regions: tuple = ()
    # windio: a blade read from a windIO turbine file (geometry/windio_mesh.py, docs/windio.md)
    file: str | None = None  # a path or a turbine shipped with windio, e.g. "IEA-15-240-RWT"
    elements_around: int = 32  # skin elements around the section (or element_size, m)
    element_size: float | None = None
    elements_per_web: int = 3
    webs: bool = True
    te_min_width: float = 0.002  # chords: sharp TEs are opened to a panel this wide
    min_gap: float = 0.004  # nd arc: nearly coincident region boundaries are spread to this
    min_width_ratio: float = 0.7  # each region keeps this fraction of its mean width along the span
    min_width_thickness: float = 0.0  # > 0: no region or TE panel narrower than this times the thickest laminate
    thickness_at: str = "mean"  # layer thickness averaged over the element's span, or at its "centre"
    te_panel_layers: str = "suction"  # a flatback TE panel: the suction-side TE stack, or the TE-to-TE "skins"
    te_filler: str = "none"  # or a material of the file: the TE filler of the file's 6x6 (docs/windio.md)
    layer_edges: str = "continuous"  # or "bonded": the skin split at its region boundaries (windio_mesh.py)
    laminate_curvature: bool = True  # plies' area scaled by (1 + kappa z) (materials/windio_layup.py)
    isotropic_fallback: bool = False  # a file without internal structure: the [material] shell

    def __post_init__(self):
        check_choice("geometry.kind", self.kind, ("blade", "plate", "windio"))
        if self.layer_edges != "continuous" and self.kind != "windio":  # windio: WindioMeshOptions checks it
            raise InputError(f"geometry.layer_edges = {self.layer_edges!r} applies to kind = 'windio' only "
                             f"(kind = {self.kind!r} meshes keep one node column at their region boundaries)")
        if self.kind == "windio":
            self._check_windio()
            return
        self._check_layup_keys()
        object.__setattr__(self, "origin", check_vector("geometry.origin", self.origin))
        object.__setattr__(self, "rotation_deg", check_vector("geometry.rotation_deg", self.rotation_deg))
        if self.kind == "blade":
            from .geometry.naca import NACA4

            NACA4.from_designation(self.naca)  # raises InputError when it does not parse
            _check_length("geometry.chord", self.chord)
            _check_length("geometry.span", self.span)
            check_range("geometry.taper_deg", self.taper_deg, -89.0, 89.0)
            check_range("geometry.twist_deg", self.twist_deg, -180.0, 180.0)
            import math

            tip = self.chord - self.span * math.tan(math.radians(self.taper_deg))
            if tip <= 0.0:
                limit = math.degrees(math.atan(self.chord / self.span))
                raise InputError(
                    f"geometry.taper_deg = {self.taper_deg:g} makes the tip chord "
                    f"c2 = c1 - Ls tan(alpha) = {tip:g} m not positive; allowed range (-89, {limit:.4g})"
                )
            _set_int(self, "sections", "geometry.sections", 1, 100000)
            check_choice("geometry.section_model", self.section_model, SECTION_MODELS)
            _set_int(self, "elements_per_skin", "geometry.elements_per_skin", 1, 10000)
            per_section = {"paper2": 2, "paper6": 6}.get(self.section_model, 2 * self.elements_per_skin)
            if self.sections * per_section > MAX_ELEMENTS:
                raise InputError(
                    f"geometry.sections = {self.sections} with {per_section} elements per section makes "
                    f"{self.sections * per_section} elements; at most {MAX_ELEMENTS} are allowed")
            check_choice("geometry.skins", self.skins, SKINS)
            check_choice("geometry.trailing_edge", self.trailing_edge, TRAILING_EDGES)
            if self.skins == "joined" and self.trailing_edge == "open":
                raise InputError(
                    "geometry.trailing_edge = 'open' leaves a gap between the skins, which cannot be "
                    "joined; use trailing_edge = 'closed' with skins = 'joined', or skins = 'open'"
                )
        else:
            _check_length("geometry.length", self.length)
            _check_length("geometry.width", self.width)
            _set_int(self, "nx", "geometry.nx", 1, 100000)
            _set_int(self, "ny", "geometry.ny", 1, 100000)
            if self.nx * self.ny > MAX_ELEMENTS:
                raise InputError(f"geometry.nx * geometry.ny = {self.nx} * {self.ny} = {self.nx * self.ny} "
                                 f"elements; at most {MAX_ELEMENTS} are allowed")
            check_choice("geometry.clamp", self.clamp, PLATE_EDGES + ("none", "simply_supported"))
        from .geometry.constraints import ROOT_CLAMPS

        if self.root_clamp is not None:
            check_choice("geometry.root_clamp", self.root_clamp, ROOT_CLAMPS)
        if self.junction is not None:
            check_choice("geometry.junction", self.junction, ("bonded", "hinged"))
            if self.junction == "bonded" and (self.kind != "blade" or self.skins == "open"):
                where = "a single plate" if self.kind != "blade" else "open skins"
                raise InputError(
                    f"geometry.junction = 'bonded' but {where} have no edge where plates meet at an angle; "
                    "leave geometry.junction out or set it to 'hinged'"
                )
        if self.junction_beta is not None:
            check_range("geometry.junction_beta", self.junction_beta, 0.0, 1.0e8, lo_open=True)
        if not isinstance(self.reduced_order, bool):
            raise InputError(f"geometry.reduced_order = {self.reduced_order!r} must be true or false")

    def windio_options(self):
        """The WindioMeshOptions of a ``kind = 'windio'`` geometry."""
        from .geometry.windio_mesh import WindioMeshOptions

        return WindioMeshOptions(sections=self.sections, elements_around=self.elements_around,
                                 element_size=self.element_size, elements_per_web=self.elements_per_web,
                                 webs=self.webs, te_min_width=self.te_min_width, min_gap=self.min_gap,
                                 min_width_ratio=self.min_width_ratio,
                                 min_width_thickness=self.min_width_thickness, thickness_at=self.thickness_at,
                                 te_panel_layers=self.te_panel_layers, te_filler=self.te_filler,
                                 layer_edges=self.layer_edges)

    def _check_windio(self) -> None:
        """kind = 'windio': the file (resolved, not read: that happens once, in build_mesh) and the mesh
        options; the NACA/plate keys and layups do not apply."""
        from .geometry.windio_blade import resolve_turbine_file

        if self.file is None:
            raise InputError("geometry.kind = 'windio' needs geometry.file (a windIO turbine YAML path or a "
                             "turbine shipped with windio, e.g. 'IEA-15-240-RWT')")
        resolve_turbine_file(self.file)
        _set_int(self, "sections", "geometry.sections", 2, 2000)
        _set_int(self, "elements_around", "geometry.elements_around", 4, 2000)
        _set_int(self, "elements_per_web", "geometry.elements_per_web", 1, 200)
        for name in ("webs", "laminate_curvature", "isotropic_fallback", "reduced_order"):
            if not isinstance(getattr(self, name), bool):
                raise InputError(f"geometry.{name} = {getattr(self, name)!r} must be true or false")
        self.windio_options()  # ranges of te_min_width, min_gap, element_size, thickness_at
        if self.layup is not None or self.regions:
            raise InputError("geometry.layup and geometry.regions do not apply to kind = 'windio': the layups "
                             "come from the file's structure.layers")
        from .geometry.constraints import ROOT_CLAMPS

        if self.root_clamp is not None:  # None: config.root_clamp_of decides ("full" for windIO blades)
            check_choice("geometry.root_clamp", self.root_clamp, ROOT_CLAMPS)
        if self.junction is not None:
            check_choice("geometry.junction", self.junction, ("bonded", "hinged"))
        if self.junction_beta is not None:
            check_range("geometry.junction_beta", self.junction_beta, 0.0, 1.0e8, lo_open=True)

    def _check_layup_keys(self) -> None:
        """geometry.layup (a name) and geometry.regions (tables -> materials.regions.Region)."""
        from .materials.regions import Region

        if self.layup is not None and not isinstance(self.layup, str):
            raise InputError(f"geometry.layup = {self.layup!r} must name a [layups.NAME] table")
        regions = self.regions
        if isinstance(regions, dict):
            regions = [regions]
        out = []
        for k, r in enumerate(regions or ()):
            if isinstance(r, Region):
                out.append(r)
                continue
            if not isinstance(r, dict):
                raise InputError(f"geometry.regions[{k}] = {r!r} must be a table (skin, chord, span, layup)")
            _reject_unknown(f"geometry.regions[{k}]", r, _fields(Region))
            if "layup" not in r:
                raise InputError(f"geometry.regions[{k}] needs a layup")
            out.append(Region(**r))
        if out and self.kind != "blade":
            raise InputError("geometry.regions need geometry.kind = 'blade'; a plate takes one geometry.layup")
        object.__setattr__(self, "regions", tuple(out))


@dataclass(frozen=True)
class MaterialConfig:
    """Isotropic, plane-stress shell material. E in Pa, rho in kg/m^3, thickness in m."""

    E: float = 1.0e9
    nu: float = 0.4
    rho: float = 1200.0
    thickness: float = 0.015

    def __post_init__(self):
        check_positive("material.E", self.E)
        check_range("material.nu", self.nu, -1.0, 0.5, lo_open=True, hi_open=True)
        check_positive("material.rho", self.rho)
        _check_length("material.thickness", self.thickness)


@dataclass(frozen=True)
class PointLoad:
    """A force (N) at a named point (``tip_le``, ``tip_mid``, ...)."""

    point: str = "tip_mid"
    force: tuple = (0.0, 0.0, 0.0)

    def __post_init__(self):
        if not isinstance(self.point, str):
            raise InputError(f"loads.point.point = {self.point!r} must be the name of a point")
        object.__setattr__(self, "force", check_vector("loads.point.force", self.force))


@dataclass(frozen=True)
class EdgeLoad:
    """A total force (N) spread uniformly along a plate edge, or along a windIO blade's LE node column
    (``edge = "le"``: a span-wise line load of force / the column's length, N/m)."""

    edge: str = "x_max"
    force: tuple = (0.0, 0.0, 0.0)

    def __post_init__(self):
        check_choice("loads.edge.edge", self.edge, PLATE_EDGES + WINDIO_EDGES)
        object.__setattr__(self, "force", check_vector("loads.edge.force", self.force))


@dataclass(frozen=True)
class AeroLoad:
    """Lift and drag per unit span (paper Eqs 38, 39) along a spanwise line of the blade.

    ``cl``/``cd``: a number (constant) or a list, one value per span station of ``stations`` (fractions of
    the span, linear interpolation). ``polar``: ``"naca4412"`` (built-in) or a CSV file with columns
    alpha_deg, cl, cd, interpolated at the local angle of attack; it overrides ``cl``/``cd``.
    """

    wind: tuple = (3.0, 0.0, 0.0)
    rho_air: float = 1.225
    line: float = 0.5
    cl: Any = 1.35
    cd: Any = 0.03
    stations: Any = None
    polar: str | None = None

    def __post_init__(self):
        object.__setattr__(self, "wind", check_vector("loads.aero.wind", self.wind))
        check_positive("loads.aero.rho_air", self.rho_air)
        check_range("loads.aero.line", self.line, 0.0, 1.0)
        if self.stations is not None:
            st = self.stations
            if not isinstance(st, (list, tuple)) or not st:
                raise InputError(f"loads.aero.stations = {st!r} must be a list of span fractions in [0, 1]")
            for i, x in enumerate(st):
                check_range(f"loads.aero.stations[{i}]", x, 0.0, 1.0)
            if any(b <= a for a, b in zip(st, st[1:])):
                raise InputError(f"loads.aero.stations = {list(st)} must be increasing span fractions")
        for name in ("cl", "cd"):
            v = getattr(self, name)
            if isinstance(v, (list, tuple)):
                if self.stations is None or len(self.stations) != len(v):
                    raise InputError(
                        f"loads.aero.{name} is a list of {len(v)} values; loads.aero.stations must "
                        "list the same number of span fractions"
                    )
                for i, x in enumerate(v):
                    check_finite(f"loads.aero.{name}[{i}]", x)
            else:
                check_finite(f"loads.aero.{name}", v)
        if self.polar is not None:
            _check_polar(self.polar)


def _check_polar(polar) -> None:
    """``loads.aero.polar`` names a built-in polar or a readable CSV polar (read here, before any model)."""
    if not isinstance(polar, str) or not polar.strip():
        raise InputError(f"loads.aero.polar = {polar!r} must be the name of a built-in polar or a CSV file")
    from .loads.aero import Polar

    try:
        Polar.resolve(polar)
    except InputError:
        raise
    except UnicodeDecodeError:
        raise InputError(f"loads.aero.polar = {polar!r} is not a text (UTF-8) CSV file") from None
    except OSError as exc:
        raise InputError(f"loads.aero.polar = {polar!r} cannot be read: {exc.strerror or exc}") from None
    except (ValueError, IndexError) as exc:
        raise InputError(f"loads.aero.polar = {polar!r} is not a CSV polar with numeric columns alpha_deg, "
                         f"cl, cd ({exc})") from None


@dataclass(frozen=True)
class LoadsConfig:
    """External loads. ``gravity``: acceleration vector in m/s^2 (paper Eq. 37)."""

    gravity: tuple = (0.0, 0.0, 0.0)
    point: tuple = ()
    edge: tuple = ()
    aero: AeroLoad | None = None

    def __post_init__(self):
        object.__setattr__(self, "gravity", check_vector("loads.gravity", self.gravity))

    @classmethod
    def from_dict(cls, d: dict) -> "LoadsConfig":
        _reject_unknown("loads", _table("loads", d), _fields(cls))
        d = dict(d)
        points = d.pop("point", [])
        edges = d.pop("edge", [])
        aero = d.pop("aero", None)
        if isinstance(points, dict):
            points = [points]
        if isinstance(edges, dict):
            edges = [edges]
        for key, items in (("point", points), ("edge", edges)):
            if not isinstance(items, list):
                raise InputError(f"loads.{key} = {items!r} must be a table or an array of tables "
                                 f"([[loads.{key}]])")
        for p in points:
            _reject_unknown("loads.point", _table("loads.point", p), _fields(PointLoad))
        for e in edges:
            _reject_unknown("loads.edge", _table("loads.edge", e), _fields(EdgeLoad))
        if aero is not None:
            _reject_unknown("loads.aero", _table("loads.aero", aero), _fields(AeroLoad))
            aero = AeroLoad(**aero)
        return cls(
            point=tuple(PointLoad(**p) for p in points),
            edge=tuple(EdgeLoad(**e) for e in edges),
            aero=aero,
            **d,
        )


@dataclass(frozen=True)
class SolverConfig:
    """Analysis and its numerical parameters.

    kind: ``static`` (Newton with load stepping), ``modes`` (natural frequencies) or ``transient``.
    """

    kind: str = "transient"
    # quadrature and tangent
    gauss: int = 4
    # static
    load_steps: int = 10
    max_iterations: int = 30
    tolerance: float = 1e-6
    linear: bool = False
    arc_length: bool = False
    max_load_factor: float = 1.0
    # modes
    n_modes: int = 6
    # transient
    integrator: str = "hht"
    t_end: float = 2.0
    dt_output: float = 0.01
    alpha: float = -0.05
    rtol: float = 1e-6
    atol: float = 1e-6
    h_initial: float = 1e-3
    h_min: float = 1e-8
    h_max: float = 1e-2
    fixed_step: bool = False
    rayleigh: tuple = (0.0, 0.0)
    safety: float = 0.9
    checkpoint_every: int | None = None  # steps between checkpoints; None: every 10 s of wall time
    # HHT's modified Newton (docs/time_integration.md): iterations per step attempt, and the tangent is
    # refreshed after a step that needed refresh_iterations or contracted more slowly than
    # refresh_contraction; raise them where a tangent costs many iterations (windIO blades: 20, 12, 0.9)
    max_newton: int = 8
    refresh_iterations: int = 4
    refresh_contraction: float = 0.5

    def __post_init__(self):
        check_choice("solver.kind", self.kind, ("static", "modes", "transient"))
        _set_int(self, "gauss", "solver.gauss", 2, 8)
        _set_int(self, "load_steps", "solver.load_steps", 1, 100000)
        _set_int(self, "max_iterations", "solver.max_iterations", 1, 1000)
        check_positive("solver.tolerance", self.tolerance)
        check_positive("solver.max_load_factor", self.max_load_factor)
        _set_int(self, "n_modes", "solver.n_modes", 1, 10000)
        check_choice("solver.integrator", self.integrator, ("hht", "explicit"))
        check_positive("solver.t_end", self.t_end)
        check_positive("solver.dt_output", self.dt_output)
        if self.kind == "transient" and self.t_end / self.dt_output > MAX_OUTPUTS:
            raise InputError(
                f"solver.t_end / solver.dt_output = {self.t_end:g} / {self.dt_output:g} = "
                f"{self.t_end / self.dt_output:.4g} output times; at most {MAX_OUTPUTS} are allowed")
        check_range("solver.alpha", self.alpha, -1.0 / 3.0, 0.0)
        check_positive("solver.rtol", self.rtol)
        check_positive("solver.atol", self.atol)
        check_positive("solver.h_initial", self.h_initial)
        check_positive("solver.h_min", self.h_min)
        check_positive("solver.h_max", self.h_max)
        if self.h_min > self.h_max:
            raise InputError(
                f"solver.h_min = {self.h_min:g} is above solver.h_max = {self.h_max:g}; "
                "the step-size floor must not exceed the ceiling"
            )
        r = check_vector("solver.rayleigh", self.rayleigh, 2)
        for i, v in enumerate(r):
            check_range(f"solver.rayleigh[{i}]", v, 0.0, None)
        object.__setattr__(self, "rayleigh", r)
        check_range("solver.safety", self.safety, 0.0, 1.0, lo_open=True)
        if self.checkpoint_every is not None:
            _set_int(self, "checkpoint_every", "solver.checkpoint_every", 1)
        _set_int(self, "max_newton", "solver.max_newton", 1, 100)
        _set_int(self, "refresh_iterations", "solver.refresh_iterations", 1, 100)
        check_range("solver.refresh_contraction", self.refresh_contraction, 0.0, 1.0)
        for name in ("linear", "arc_length", "fixed_step"):
            if not isinstance(getattr(self, name), bool):
                raise InputError(f"solver.{name} = {getattr(self, name)!r} must be true or false")


@dataclass(frozen=True)
class OutputConfig:
    """Where and what to write. ``vtk_subdivisions``: samples per element edge in VTK output."""

    dir: str = "results"
    vtk: bool = True
    vtk_subdivisions: int = 4
    plots: bool = True

    def __post_init__(self):
        if not isinstance(self.dir, str) or not self.dir.strip():
            raise InputError(f"output.dir (--out) = {self.dir!r} must be the path of a folder")
        _set_int(self, "vtk_subdivisions", "output.vtk_subdivisions", 1, 64)
        for name in ("vtk", "plots"):
            if not isinstance(getattr(self, name), bool):
                raise InputError(f"output.{name} = {getattr(self, name)!r} must be true or false")


@dataclass(frozen=True)
class RuntimeConfig:
    """Taichi back end: ``arch`` (cpu, cuda, vulkan, gpu) and ``precision`` (f64 or f32)."""

    arch: str = "cpu"
    precision: str = "f64"

    def __post_init__(self):
        check_choice("runtime.arch", self.arch, ("cpu", "cuda", "vulkan", "metal", "gpu"))
        check_choice("runtime.precision", self.precision, ("f64", "f32"))


@dataclass(frozen=True)
class RotorConfig:
    """``[rotor]``: the blade turns about a hub axis (ancf_taichi/rotor.py, docs/rotation.md).

    ``axis`` (any length but zero) through ``origin`` (m); the root point (centroid of the clamped nodes)
    is put at ``hub_radius`` (m) from the axis along the span; ``pitch_deg`` turns the blade about its
    span, ``cone_deg`` tilts the span towards +axis, ``azimuth_deg`` is the initial angle about the axis.
    Speed: ``rpm`` or ``omega`` (rad/s), not both; ``spin_up`` = T_s (s): Kane, Ryan and Banerjee's ramp
    from rest to that speed in T_s (transient runs).
    """

    axis: tuple = (0.0, 0.0, 1.0)
    origin: tuple = (0.0, 0.0, 0.0)
    hub_radius: float = 0.0
    cone_deg: float = 0.0
    pitch_deg: float = 0.0
    azimuth_deg: float = 0.0
    rpm: float | None = None
    omega: float | None = None
    spin_up: float | None = None

    def __post_init__(self):
        import math

        axis = check_vector("rotor.axis", list(self.axis))
        if math.sqrt(sum(a * a for a in axis)) < 1e-12:
            raise InputError(f"rotor.axis = {list(axis)} must not be the zero vector")
        object.__setattr__(self, "axis", axis)
        object.__setattr__(self, "origin", check_vector("rotor.origin", list(self.origin)))
        check_range("rotor.hub_radius", self.hub_radius, 0.0, None)
        check_range("rotor.cone_deg", self.cone_deg, -90.0, 90.0, lo_open=True, hi_open=True)
        check_range("rotor.pitch_deg", self.pitch_deg, -180.0, 180.0)
        check_range("rotor.azimuth_deg", self.azimuth_deg, -360.0, 360.0)
        if self.rpm is not None and self.omega is not None:
            raise InputError(f"rotor.rpm = {self.rpm} and rotor.omega = {self.omega}: give one speed, not both")
        if self.rpm is not None:
            check_range("rotor.rpm", self.rpm, 0.0, None)
        if self.omega is not None:
            check_range("rotor.omega", self.omega, 0.0, None)
        if self.spin_up is not None:
            check_positive("rotor.spin_up", self.spin_up)

    @property
    def omega_rad_s(self) -> float:
        """The (final) speed in rad/s (0 when neither rpm nor omega is given)."""
        import math

        if self.omega is not None:
            return float(self.omega)
        if self.rpm is not None:
            return float(self.rpm) * 2.0 * math.pi / 60.0
        return 0.0


@dataclass(frozen=True)
class Case:
    geometry: GeometryConfig = field(default_factory=GeometryConfig)
    material: MaterialConfig = field(default_factory=MaterialConfig)
    loads: LoadsConfig = field(default_factory=LoadsConfig)
    solver: SolverConfig = field(default_factory=SolverConfig)
    output: OutputConfig = field(default_factory=OutputConfig)
    runtime: RuntimeConfig = field(default_factory=RuntimeConfig)
    name: str = "case"
    # composite skins: raw [materials.NAME] and [layups.NAME] tables, validated on load (materials/)
    materials: dict = field(default_factory=dict)
    layups: dict = field(default_factory=dict)

    def __post_init__(self):
        self.laminates()  # validates materials, layups and the geometry's references to them

    def laminates(self) -> dict:
        """{name: materials.Laminate} of the case's [layups.*] (empty without layups)."""
        from .materials.laminate import Laminate
        from .materials.ply import Ply

        for sec in ("materials", "layups"):
            if not isinstance(getattr(self, sec), dict):
                raise InputError(f"[{sec}] must be a table of named tables")
        plies = {name: Ply.from_dict(name, d) for name, d in self.materials.items()}
        lams = {name: Laminate.from_dict(name, d, plies) for name, d in self.layups.items()}
        g = self.geometry
        if g.layup is not None and g.layup not in lams:
            raise InputError(f"geometry.layup = {g.layup!r} is not defined; [layups.*]: {sorted(lams)}")
        for k, r in enumerate(g.regions):
            if r.layup not in lams:
                raise InputError(f"geometry.regions[{k}].layup = {r.layup!r} is not defined; "
                                 f"[layups.*]: {sorted(lams)}")
        return lams

    @property
    def is_composite(self) -> bool:
        """True when the geometry names layups or is a windIO blade with its structure (else the
        isotropic [material] shorthand)."""
        g = self.geometry
        if g.kind == "windio":
            return True  # the file's layups; materials/skin.py falls back on request (isotropic_fallback)
        return g.layup is not None or bool(g.regions)
    rotor: RotorConfig | None = None  # [rotor]: a rotating blade (absent: the blade stands still)

    @classmethod
    def from_dict(cls, data: dict, name: str = "case") -> "Case":
        sections = {
            "geometry": GeometryConfig,
            "material": MaterialConfig,
            "solver": SolverConfig,
            "output": OutputConfig,
            "runtime": RuntimeConfig,
        }
        _reject_unknown("case", data, list(sections) + ["loads", "name", "materials", "layups", "rotor"])
        if "name" in data and (not isinstance(data["name"], str) or not data["name"].strip()):
            raise InputError(f"name = {data['name']!r} must be a non-empty string")
        kw: dict[str, Any] = {"name": str(data.get("name", name))}
        for key, klass in sections.items():
            d = data.get(key, {})
            if not isinstance(d, dict):
                raise InputError(f"[{key}] must be a table")
            _reject_unknown(key, d, _fields(klass))
            try:
                kw[key] = klass(**d)
            except TypeError as exc:  # pragma: no cover - guarded by _reject_unknown
                raise InputError(f"[{key}]: {exc}") from None
        kw["loads"] = LoadsConfig.from_dict(data.get("loads", {}))
        for key in ("materials", "layups"):
            d = data.get(key, {})
            if not isinstance(d, dict) or not all(isinstance(v, dict) for v in d.values()):
                raise InputError(f"[{key}] must hold named tables, e.g. [{key}.NAME]")
            kw[key] = {k: dict(v) for k, v in d.items()}
        if "rotor" in data:
            d = data["rotor"]
            if not isinstance(d, dict):
                raise InputError("[rotor] must be a table")
            _reject_unknown("rotor", d, _fields(RotorConfig))
            kw["rotor"] = RotorConfig(**d)
        return cls(**kw)

    @classmethod
    def load(cls, path: str | Path) -> "Case":
        return cls.from_dict(read_case_file(path), name=Path(path).stem)

    def replace(self, **sections) -> "Case":
        """A copy with some sections replaced, e.g. ``case.replace(solver=SolverConfig(kind='modes'))``."""
        return dataclasses.replace(self, **sections)


def read_case_file(path: str | Path) -> dict:
    """The raw TOML table of a case file; a missing or malformed file is an InputError."""
    if not str(path).strip():
        raise InputError("case file '' is an empty path; give the path of a TOML file")
    path = Path(path)
    if path.is_dir():
        raise InputError(f"case file {str(path)!r} is a folder, not a TOML file")
    if not path.exists():
        raise InputError(f"case file {str(path)!r} does not exist")
    if not path.is_file():
        raise InputError(f"case file {str(path)!r} is not a regular file (a device, pipe or socket)")
    try:
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"case file {str(path)!r} is not UTF-8 text (byte {exc.start}); "
                         "a TOML case file is UTF-8") from None
    except OSError as exc:
        raise InputError(f"case file {str(path)!r} cannot be read: {exc.strerror or exc}") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"case file {str(path)!r} is not valid TOML: {exc}") from None


def root_clamp_of(case) -> str:
    """The root clamp a case's model gets: ``geometry.root_clamp`` when the case names it, else

    * ``"rotation"`` (the Kirchhoff clamp) for blades: it leaves the root's membrane strains free and
      takes the first-order span error of the full clamp away (docs/span_convergence.md; Example 1
      against CalculiX in docs/validation.md: tip deflection -5 % -> -0.6 % at 8 sections, and no early
      skin bifurcation at 0.23 g at 8 sections);
    * ``"full"`` for plates (their verification cases are the paper-era cantilevers), for the paper's
      reduced-order model (Sec. 7, the paper's clamp) and for cases with a ``[rotor]`` table (the
      prescribed root motion of a rotor transient turns only the full clamp, rotor.py; the hub-frame
      analyses of the same case use the same clamp).
    """
    g = case.geometry
    if g.root_clamp is not None:
        return g.root_clamp
    if g.kind != "blade" or g.reduced_order or getattr(case, "rotor", None) is not None:
        return "full"
    return "rotation"


def default_case() -> Case:
    """The built-in default case: the paper's Example 1 blade (Sec. 6) under gravity for 2 s, with the
    paper's full root clamp (named: a blade case that leaves it out gets the Kirchhoff clamp,
    root_clamp_of)."""
    return Case(
        name="example1",
        geometry=GeometryConfig(
            kind="blade", naca="4412", chord=2.0, span=10.0, taper_deg=0.0, twist_deg=25.0,
            sections=1, section_model="paper6", skins="joined", root_clamp="full",
        ),
        material=MaterialConfig(E=1.0e9, nu=0.4, rho=1200.0, thickness=0.015),
        loads=LoadsConfig(gravity=(0.0, 0.0, -9.81)),
        solver=SolverConfig(kind="transient", t_end=2.0, rtol=1e-6, atol=1e-6),
    )
