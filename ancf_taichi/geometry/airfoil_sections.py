"""Airfoils given by coordinates, blended along the span by relative thickness (pure numpy, scipy).

The ``fit`` section model of sections.py interpolates the exact NACA surface and its exact derivative at
the nodes. Here the surface is a closed airfoil given by points (windIO order: from the trailing edge
(TE) over the suction side around the leading edge (LE) and back along the pressure side to the TE, in
chord units, LE at x = 0, TE at x = 1): the same idea with the analytic surface replaced by an
interpolating curve of the points.

Curve of one airfoil
    The LE is the point of smallest x. Each side (TE -> LE on the suction side, LE -> TE on the pressure
    side) is parametrised by its own normalised arc length t in [0, 1] (cumulative chord length of the
    points) and interpolated with a shape-preserving PCHIP in x(t) and y(t) (no overshoot between the
    file's points, as the windIO tools interpolate airfoil shapes).

Blending along the span (the rule used)
    The blade's relative thickness rthick(s) (``outer_shape.rthick``) selects, at each span position,
    the two airfoils of the blade whose relative thicknesses bracket it (airfoils with equal rthick are
    counted once); the section is their pointwise blend at equal side-arc parameter t,
    r(t) = (1 - w) r_a(t) + w r_b(t), w = (rthick - rthick_a) / (rthick_b - rthick_a): linear in relative
    thickness, as WISDEM does (with linear instead of its PCHIP weights across all airfoils). Beyond the
    thickest or thinnest airfoil the nearest one is used.

Section curve
    A blended airfoil is resampled densely (``SAMPLES`` points per side, cosine-spaced in t so the LE is
    resolved) and interpolated as one curve of the normalised surface arc length ``nd`` in [0, 1], 0 at
    the suction-side TE, 1 at the pressure-side TE (windIO's ``nd_arc``; the flatback segment between the
    two TE points is not part of it), by a cubic spline of x(nd), y(nd) (C2 through the LE).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline, PchipInterpolator

from ..errors import InputError

SAMPLES = 200  # points per side of a resampled airfoil


def _side_arc(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])
    return s / s[-1]


@dataclass(frozen=True)
class CoordinateAirfoil:
    """A closed airfoil from its coordinates (chord units), as two PCHIP sides.

    ``suction(t)`` runs from the TE (t = 0) to the LE (t = 1), ``pressure(t)`` from the LE (t = 0) to the
    TE (t = 1); both return (n, 2) points (x, y).
    """

    name: str
    rthick: float
    _ss: tuple
    _ps: tuple

    @classmethod
    def from_points(cls, name: str, x, y, rthick: float | None = None) -> "CoordinateAirfoil":
        x, y = np.asarray(x, float), np.asarray(y, float)
        if x.ndim != 1 or x.shape != y.shape or x.size < 5:
            raise InputError(f"airfoil {name!r}: coordinates need at least 5 (x, y) points")
        keep = np.concatenate([[True], np.hypot(np.diff(x), np.diff(y)) > 1e-12])  # drop repeated points
        x, y = x[keep], y[keep]
        i_le = int(np.argmin(x))
        if i_le in (0, x.size - 1):
            raise InputError(f"airfoil {name!r}: the leading edge (smallest x) is an end point; the "
                             "coordinates must run TE -> suction side -> LE -> pressure side -> TE")
        xs, ys = x[: i_le + 1], y[: i_le + 1]
        xp, yp = x[i_le:], y[i_le:]
        if np.mean(ys) < np.mean(yp):
            raise InputError(f"airfoil {name!r}: the first half of the coordinates lies below the second; "
                             "windIO airfoils run from the TE over the suction (upper) side first")
        ts, tp = _side_arc(xs, ys), _side_arc(xp, yp)
        af = cls(name, float("nan"), (PchipInterpolator(ts, xs), PchipInterpolator(ts, ys)),
                 (PchipInterpolator(tp, xp), PchipInterpolator(tp, yp)))
        t = float(af.max_thickness()) if rthick is None or not np.isfinite(rthick) else float(rthick)
        object.__setattr__(af, "rthick", t)
        return af

    def suction(self, t) -> np.ndarray:
        t = np.atleast_1d(np.asarray(t, float))
        return np.stack([self._ss[0](t), self._ss[1](t)], axis=-1)

    def pressure(self, t) -> np.ndarray:
        t = np.atleast_1d(np.asarray(t, float))
        return np.stack([self._ps[0](t), self._ps[1](t)], axis=-1)

    def max_thickness(self, n: int = 2001) -> float:
        """Largest suction-minus-pressure distance at equal x (chord units)."""
        return max_thickness(self.suction(np.linspace(0, 1, n)), self.pressure(np.linspace(0, 1, n)))


def max_thickness(ss: np.ndarray, ps: np.ndarray) -> float:
    """Max over x of y_suction(x) - y_pressure(x) of two sides given as (n, 2) point lists."""
    xs, ys = ss[::-1, 0], ss[::-1, 1]  # LE -> TE
    order_s, order_p = np.argsort(xs), np.argsort(ps[:, 0])
    x = np.linspace(max(xs.min(), ps[:, 0].min()), min(xs.max(), ps[:, 0].max()), 2001)
    return float(np.max(np.interp(x, xs[order_s], ys[order_s]) - np.interp(x, ps[order_p, 0], ps[order_p, 1])))


def _cosine(n: int) -> np.ndarray:
    return 0.5 * (1.0 - np.cos(np.pi * np.linspace(0.0, 1.0, n)))


@dataclass(frozen=True)
class SectionCurve:
    """One blended airfoil as a curve of the normalised surface arc ``nd`` (0 suction TE, 1 pressure TE).

    ``points(nd)`` (n, 2) in chord units, ``tangent(nd)`` (n, 2) d(point)/d(nd), ``arc_length`` the
    surface length in chord units (without the flatback segment), ``te_gap`` the distance between the
    two TE points (chord units), ``rthick`` the blend's maximum thickness.
    """

    x: CubicSpline
    y: CubicSpline
    arc_length: float
    te_gap: float
    rthick: float

    def points(self, nd) -> np.ndarray:
        nd = np.atleast_1d(np.asarray(nd, float))
        return np.stack([self.x(nd), self.y(nd)], axis=-1)

    def tangent(self, nd) -> np.ndarray:
        nd = np.atleast_1d(np.asarray(nd, float))
        return np.stack([self.x(nd, 1), self.y(nd, 1)], axis=-1)


def section_curve(ss: np.ndarray, ps: np.ndarray) -> SectionCurve:
    """The curve of sides ``ss`` (TE -> LE) and ``ps`` (LE -> TE), (n, 2) each, sharing the LE point."""
    pts = np.concatenate([ss, ps[1:]], axis=0)
    seg = np.hypot(*np.diff(pts, axis=0).T)
    keep = np.concatenate([[True], seg > 1e-14])
    pts = pts[keep]
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
    nd = s / s[-1]
    gap = float(np.hypot(*(pts[0] - pts[-1])))
    return SectionCurve(CubicSpline(nd, pts[:, 0]), CubicSpline(nd, pts[:, 1]), float(s[-1]), gap,
                        max_thickness(ss, ps))


class AirfoilBlend:
    """The blade's airfoils by relative thickness and their blend at any span position.

    Parameters
    ----------
    airfoils : list of CoordinateAirfoil
        The blade's airfoils (duplicates by relative thickness are dropped, the first kept).
    rthick : callable
        Relative thickness of the blade along the span, s in [0, 1] -> rthick.
    """

    def __init__(self, airfoils, rthick):
        by_t = {}
        for af in airfoils:
            key = round(float(af.rthick), 9)
            by_t.setdefault(key, af)
        self.airfoils = [by_t[k] for k in sorted(by_t)]  # ascending relative thickness
        self.thickness = np.array([af.rthick for af in self.airfoils])
        self.rthick = rthick
        self._t = _cosine(SAMPLES)
        self._sides = [(af.suction(self._t), af.pressure(self._t)) for af in self.airfoils]
        self._cache: dict = {}

    def weights(self, rthick: float) -> tuple[int, int, float]:
        """(a, b, w): the bracketing airfoils' indices and the weight of b (linear in rthick)."""
        th = self.thickness
        if th.size == 1 or rthick <= th[0]:
            return 0, 0, 0.0
        if rthick >= th[-1]:
            return th.size - 1, th.size - 1, 0.0
        b = int(np.searchsorted(th, rthick))
        a = b - 1
        return a, b, float((rthick - th[a]) / (th[b] - th[a]))

    def curve(self, s: float) -> SectionCurve:
        """The section curve at span position s (cached)."""
        key = round(float(s), 12)
        c = self._cache.get(key)
        if c is None:
            a, b, w = self.weights(float(self.rthick(s)))
            ss = (1 - w) * self._sides[a][0] + w * self._sides[b][0]
            ps = (1 - w) * self._sides[a][1] + w * self._sides[b][1]
            c = section_curve(ss, ps)
            if len(self._cache) > 4096:
                self._cache.clear()
            self._cache[key] = c
        return c


def point_curve_distance(points: np.ndarray, polyline: np.ndarray) -> np.ndarray:
    """(n,) distance of each point (n, 2) to a polyline (m, 2): the nearest of its segments."""
    a, b = polyline[:-1], polyline[1:]
    d = b - a
    L2 = np.maximum(np.einsum("ij,ij->i", d, d), 1e-300)
    out = np.empty(len(points))
    for k, p in enumerate(points):
        t = np.clip(np.einsum("ij,ij->i", p - a, d) / L2, 0.0, 1.0)
        q = a + t[:, None] * d
        out[k] = np.sqrt(np.min(np.einsum("ij,ij->i", p - q, p - q)))
    return out
