"""The surface of a windIO blade and its region boundaries (pure numpy): the geometry that the ANCF
mesh (``windio_mesh.py``) and the CalculiX shells (``io/calculix_windio.py``) are built on.

* :class:`BladeSurface` - the blade's outer surface r(s, nd) in the blade-root frame: planform (chord,
  twist, section offsets, reference axis with prebend and sweep, PCHIPs of the file's grids) and the
  airfoils blended by relative thickness (``airfoil_sections.py``);
* :class:`Keypoints` - the region boundaries around the section as functions of s (layer edges, web
  attachments, the TE panel's corners) and the node columns between them;
* :func:`layer_span_range`, :func:`web_span_range` - where along the span a layer or a web exists.

Frame, conventions and choices: ``windio_mesh.py``'s docstring and docs/windio.md ("The ANCF shell mesh").
"""
from __future__ import annotations

import logging
from typing import TYPE_CHECKING

import numpy as np
from scipy.interpolate import PchipInterpolator
from scipy.optimize import brentq

from .airfoil_sections import AirfoilBlend, CoordinateAirfoil

if TYPE_CHECKING:  # pragma: no cover - the options live with the mesh that they configure
    from .windio_mesh import WindioMeshOptions

log = logging.getLogger(__name__)

#: smallest interval width along the span, relative to its mean (Keypoints)
MIN_WIDTH_RATIO = 0.7


def _pchip(grid, values):
    grid, values = np.asarray(grid, float), np.asarray(values, float)
    if grid.size < 2:
        return lambda s: np.full(np.shape(s), values[0] if values.size else 0.0)
    if grid.size == 2:
        return lambda s: np.interp(s, grid, values)
    return PchipInterpolator(grid, values, extrapolate=True)


class BladeSurface:
    """The outer surface of a windIO blade: points at (s, nd) in the blade-root frame (m)."""

    def __init__(self, bd):
        self.bd = bd
        self.length = bd.length
        self.axis = PchipInterpolator(bd.span_grid, bd.reference_axis, axis=0)
        self.chord = _pchip(bd.chord.grid, bd.chord.values)
        self.twist = _pchip(bd.twist.grid, bd.twist.values)
        self.offset_y = _pchip(bd.section_offset_y.grid, bd.section_offset_y.values)
        self.offset_x = _pchip(bd.section_offset_x.grid, bd.section_offset_x.values)
        airfoils = [CoordinateAirfoil.from_points(a.name, a.x, a.y, a.rthick) for a in bd.airfoils]
        self.blend = AirfoilBlend(airfoils, _pchip(bd.rthick.grid, bd.rthick.values))

    def curve(self, s):
        return self.blend.curve(s)

    def to_blade(self, s: float, pts: np.ndarray, vector: bool = False) -> np.ndarray:
        """(n, 3) blade-frame points (or vectors) of airfoil-frame (chord units) points (n, 2) at s."""
        c, th = float(self.chord(s)), np.radians(float(self.twist(s)))
        u = c * pts[:, 0] - (0.0 if vector else float(self.offset_y(s)))
        v = c * pts[:, 1] + (0.0 if vector else float(self.offset_x(s)))
        ct, st = np.cos(th), np.sin(th)
        out = np.stack([v * ct + u * st, -v * st + u * ct, np.zeros_like(u)], axis=-1)
        return out if vector else out + self.axis(s)[None, :]

    def from_blade(self, s: float, r: np.ndarray) -> np.ndarray:
        """Inverse of :meth:`to_blade`: (n, 2) airfoil-frame points (chord units) of blade points (n, 3)."""
        c, th = float(self.chord(s)), np.radians(float(self.twist(s)))
        d = r - self.axis(s)[None, :]
        ct, st = np.cos(th), np.sin(th)
        v = d[:, 0] * ct - d[:, 1] * st
        u = d[:, 0] * st + d[:, 1] * ct
        return np.stack([(u + float(self.offset_y(s))) / c, (v - float(self.offset_x(s))) / c], axis=-1)

    def point(self, s: float, nd) -> np.ndarray:
        return self.to_blade(s, self.curve(s).points(nd))

    def d_dnd(self, s: float, nd) -> np.ndarray:
        return self.to_blade(s, self.curve(s).tangent(nd), vector=True)

    def te_cut(self, s: float, width: float) -> float:
        """nd distance delta of the TE panel corners from the TE points: 0 where the TE gap is at least
        ``width`` chords, else the delta at which |P(delta) - P(1 - delta)| = width chords."""
        cv = self.curve(s)
        if cv.te_gap >= width:
            return 0.0
        f = lambda d: float(np.hypot(*(cv.points(d)[0] - cv.points(1.0 - d)[0]))) - width
        return brentq(f, 0.0, 0.25, xtol=1e-12)


def _same(f, g, samples) -> bool:
    return bool(np.max(np.abs(f(samples) - g(samples))) < 1e-6)


class Keypoints:
    """The region boundaries around the section as functions of s, and the node columns between them."""

    def __init__(self, surface: BladeSurface, opt: WindioMeshOptions, webs: list):
        self.surface, self.opt = surface, opt
        bd = surface.bd
        probe = np.linspace(0.0, 1.0, 101)
        funcs, names = [], []

        active: list = []  # per keypoint: the span range where one of its layers (or its web) exists

        def add(dist, name, span):
            if dist is None:
                return None
            f = dist  # linear in s, as the file's thicknesses (Distribution.__call__)
            v = f(probe)
            if np.all(v <= 1e-9) or np.all(v >= 1 - 1e-9):
                return None  # the TE itself
            for k, g in enumerate(funcs):
                if _same(f, g, probe):
                    if span is not None:
                        lo, hi = active[k] if active[k] is not None else span
                        active[k] = (min(lo, span[0]), max(hi, span[1]))
                    return k
            funcs.append(f)
            names.append(name)
            active.append(span)
            return len(funcs) - 1

        self.layer_arcs = {}
        for ly in bd.layers:
            if ly.web is None:
                self.layer_arcs[ly.name] = (ly.start_nd_arc, ly.end_nd_arc)
                span = layer_span_range(ly)
                add(ly.start_nd_arc, f"{ly.name}.start", span)
                add(ly.end_nd_arc, f"{ly.name}.end", span)
        self.web_keys = {}
        for w in webs:
            span = web_span_range(bd, w.name)
            self.web_keys[w.name] = (add(w.start_nd_arc, f"{w.name}.start", span),
                                     add(w.end_nd_arc, f"{w.name}.end", span))
        # a boundary follows the file only where its layer (or web) exists; beyond, it keeps the
        # position it has at the end of that range (a region without thickness needs no true edge, and
        # one that vanishes at the root or tip would otherwise become a sliver)
        self.file_funcs = funcs
        self.active = [a if a is not None else (0.0, 1.0) for a in active]
        self.funcs = [_frozen(f, lo, hi) for f, (lo, hi) in zip(funcs, self.active)]
        self.names = names
        self._arc = {ly: (a if a is not None else (lambda s: 0.0), b if b is not None else (lambda s: 1.0))
                     for ly, (a, b) in self.layer_arcs.items()}
        # the thickest skin laminate along the span (the stack sum at the worst nd of a station), on a grid:
        # no region and no TE panel is narrower than min_width_thickness times it. A strip narrower than
        # its laminate is thick is outside plate theory, and its stiffness across the strip (~ E t^3 / w^3)
        # sets the largest eigenvalue of K: a 5 mm TE panel under 0.1 m of laminate gave 1e14 N/m, a
        # rounding level of 1e-6 |Q_e| in the elastic force and a stiffness ratio that stalled HHT's Newton
        # at loose tolerances (docs/windio.md, "Narrow strips"). Off by default: widening the sharp TE's
        # panel to the laminate's thickness replaces the pressure-side TE reinforcement there.
        self.t_grid = np.linspace(0.0, 1.0, 101 if opt.min_width_thickness > 0.0 else 2)
        self.t_max = np.array([self._thickest(bd, s) if opt.min_width_thickness > 0.0 else 0.0
                               for s in self.t_grid])
        # the smallest width of each interval: min_gap, and MIN_WIDTH_RATIO of its mean width along the
        # span (a region that vanishes at the root or tip would otherwise become a sliver whose Hermite
        # edge cannot share r_x with its wide neighbour; such regions have no thickness there)
        samples = np.linspace(0.0, 1.0, 21)
        self.min_width = None
        nd_mean = np.mean([np.diff(self.sorted_keypoints(s)[0]) for s in samples], axis=0)
        self.min_width = np.maximum(opt.min_gap, opt.min_width_ratio * nd_mean)
        # element counts per interval from the mean physical widths
        widths = np.array([np.diff(self.sorted_keypoints(s)[0]) * surface.curve(s).arc_length
                           * float(surface.chord(s)) for s in samples])  # (21, n_int)
        mean = widths.mean(axis=0)
        if opt.element_size is not None:
            n = np.maximum(1, np.ceil(mean / opt.element_size)).astype(int)
        else:
            n = np.maximum(1, np.round(opt.elements_around * mean / mean.sum())).astype(int)
        self.per_interval = n
        self.offsets = np.concatenate([[0], np.cumsum(n)])  # column of each keypoint (increasing nd)
        self.mean_widths = mean

    def _thickest(self, bd, s: float, samples: int = 64) -> float:
        """The thickest skin stack (m) at s: the sum of the covering skin layers' thicknesses, largest over
        nd."""
        layers = {ly.name: ly for ly in bd.layers if ly.web is None}
        best = 0.0
        for nd in (np.arange(samples) + 0.5) / samples:
            best = max(best, sum(float(layers[name].thickness(s)) for name in self.layers_at(s, nd)))
        return best

    def thickest(self, s: float) -> float:
        """The thickest skin laminate at s (m), interpolated on the keypoints' span grid."""
        return float(np.interp(s, self.t_grid, self.t_max))

    def te_width(self, s: float) -> float:
        """Width of the TE panel where the TE is cut (chords): ``te_min_width``, or the thickest laminate
        times ``min_width_thickness`` where that is wider."""
        return max(self.opt.te_min_width,
                   self.opt.min_width_thickness * self.thickest(s) / float(self.surface.chord(s)))

    def sorted_keypoints(self, s: float) -> tuple[np.ndarray, np.ndarray]:
        """(nd (m,), ids (m,)) the keypoints at s in increasing nd, TE corners first and last (ids -1, -2),
        spread to at least min_gap, min_width_ratio of the mean width and min_width_thickness laminates."""
        delta = self.surface.te_cut(s, self.te_width(s))
        raw = np.array([float(f(s)) for f in self.funcs])
        raw = np.clip(raw, delta, 1.0 - delta)
        order = np.argsort(raw, kind="stable")
        nd = np.concatenate([[delta], raw[order], [1.0 - delta]])
        ids = np.concatenate([[-1], order, [-2]])
        gap = np.full(nd.size - 1, self.opt.min_gap) if self.min_width is None else self.min_width.copy()
        if self.opt.min_width_thickness > 0.0:
            scale = self.surface.curve(s).arc_length * float(self.surface.chord(s))  # m per unit nd
            gap = np.maximum(gap, self.opt.min_width_thickness * self.thickest(s) / scale)
        if gap.sum() > 0.9 * (nd[-1] - nd[0]):
            gap *= 0.9 * (nd[-1] - nd[0]) / gap.sum()
        for _ in range(500):
            d = np.diff(nd)
            bad = np.nonzero(d < gap * (1 - 1e-9))[0]
            if bad.size == 0:
                break
            for k in bad:
                mid = 0.5 * (nd[k] + nd[k + 1])
                lo, hi = mid - 0.5 * gap[k], mid + 0.5 * gap[k]
                if k == 0:
                    lo, hi = nd[0], nd[0] + gap[k]
                elif k + 1 == nd.size - 1:
                    lo, hi = nd[-1] - gap[k], nd[-1]
                nd[k], nd[k + 1] = lo, hi
        else:
            log.warning("windio mesh: region boundaries at s = %.4f could not be spread to their minimum "
                        "widths", s)
        return nd, ids

    def shift(self, s: float) -> float:
        """Largest distance (nd) by which the spreading moved a keypoint at s from the file's position."""
        nd, ids = self.sorted_keypoints(s)
        raw = np.array([float(self.funcs[i](s)) for i in ids[1:-1]])
        return float(np.max(np.abs(nd[1:-1] - raw))) if raw.size else 0.0

    def columns(self, s: float) -> np.ndarray:
        """(n_cols,) nd of the skin node columns at s, in element-x order (PS corner -> LE -> SS corner)."""
        nd, _ = self.sorted_keypoints(s)
        parts = [np.linspace(nd[k], nd[k + 1], n + 1)[:-1] for k, n in enumerate(self.per_interval)]
        return np.concatenate(parts + [nd[-1:]])[::-1]

    def column_of(self, s: float, key: int) -> int:
        """The element-x column index of keypoint ``key`` at s."""
        _, ids = self.sorted_keypoints(s)
        rank = int(np.nonzero(ids == key)[0][0])
        n_cols = int(self.offsets[-1]) + 1
        return n_cols - 1 - int(self.offsets[rank])

    def layers_at(self, s: float, nd: float) -> list[str]:
        """Shell layers whose arc covers nd at s (file order)."""
        out = []
        for name, (fa, fb) in self._arc.items():
            a, b = float(fa(s)), float(fb(s))
            inside = (a <= nd <= b) if a <= b else (nd >= a or nd <= b)
            if inside:
                out.append(name)
        return out


def _frozen(f, lo: float, hi: float):
    """f(s) inside [lo, hi], f(lo) before and f(hi) after."""
    return lambda s: f(np.clip(s, lo, hi))


def layer_span_range(layer) -> tuple[float, float] | None:
    """(s0, s1): where the layer has thickness, in the sense of the file's linear interpolation (from the
    last grid point of zero thickness before the first positive one to the first after the last)."""
    g, t = layer.thickness.grid, layer.thickness.values
    pos = np.nonzero(t > 0)[0]
    if pos.size == 0:
        return None
    return float(g[max(pos[0] - 1, 0)]), float(g[min(pos[-1] + 1, g.size - 1)])


def web_span_range(bd, web_name: str) -> tuple[float, float] | None:
    """(s0, s1): the first and last grid positions where the web's layers have thickness."""
    s_all = []
    for ly in bd.layers:
        if ly.web == web_name:
            g = ly.thickness.grid[ly.thickness.values > 0]
            s_all.extend(g.tolist())
    if not s_all:
        return None
    return float(min(s_all)), float(max(s_all))
