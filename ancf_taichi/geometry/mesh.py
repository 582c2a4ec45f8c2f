"""The mesh handed from geometry to the model: reference nodal coordinates, connectivity, constraints.

Nodal coordinates (DESIGN.md convention), 9 per node::

    e_node = [ r (3) | r_x (3) | r_y (3) ]

``r_x`` and ``r_y`` are derivatives of the position with respect to the *element's own* coordinates
x in [0, a] and y in [0, b]; a node shared by several elements is only consistent when those elements
measure x (and y) with the same parameter, which the mesh generators guarantee.

Element node order, counter-clockwise seen from outside (the normal r_x x r_y points out)::

    y
    ^
    3 (0,b) ------- 2 (a,b)
    |                 |
    0 (0,0) ------- 1 (a,0)  --> x
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Tie:
    """Exact linear relation ``q[9*node + c] = factor * q[9*master + c]`` for each ``c`` in components."""

    node: int
    master: int
    components: tuple
    factor: float = 1.0


@dataclass(frozen=True)
class Mesh:
    """ANCF thin-plate mesh in its reference (stress-free) configuration.

    Attributes
    ----------
    nodes : (n_nodes, 9) float
        Reference nodal coordinates e0 = [r, r_x, r_y] per node, m.
    elements : (n_elem, 4) int
        Node indices in the order (0,0), (a,0), (a,b), (0,b).
    size : (n_elem, 2) float
        Element parameter lengths (a, b), m.
    points : dict
        Named points -> (element, x, y), local coordinates in [0, a] x [0, b].
    clamped : (n_clamped,) int
        Nodes whose 9 coordinates are held at their reference values.
    ties : tuple of Tie
        Junctions between nodes (skins joined along the leading and trailing edges).
    fixed_components : (n_fixed, 2) int
        Further single coordinates (node, component) held at the reference value (reduced order).
    junctions : (n_junction, 4) int
        Edges where two plates meet at an angle: (element A, side of A, element B, side of B), sides
        0 .. 3 = x_min, x_max, y_min, y_max of the element's own coordinates. The ties make r and the
        along-edge gradient continuous there; a bonded junction (element/junction.py) keeps the angle.
    kind : str
        "blade" or "plate".
    info : dict
        Generator metadata (skin of each element, span station of each node, ...).
    """

    nodes: np.ndarray
    elements: np.ndarray
    size: np.ndarray
    points: dict = field(default_factory=dict)
    clamped: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    ties: tuple = ()
    fixed_components: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), dtype=np.int64))
    junctions: np.ndarray = field(default_factory=lambda: np.zeros((0, 4), dtype=np.int64))
    kind: str = "plate"
    info: dict = field(default_factory=dict)

    @property
    def n_nodes(self) -> int:
        return int(self.nodes.shape[0])

    @property
    def n_elements(self) -> int:
        return int(self.elements.shape[0])

    @property
    def n_dofs(self) -> int:
        return 9 * self.n_nodes

    def element_dofs(self) -> np.ndarray:
        """(n_elem, 36) global coordinate index of each element coordinate."""
        base = 9 * self.elements[:, :, None] + np.arange(9)[None, None, :]
        return base.reshape(self.n_elements, 36)

    def element_coordinates(self, q: np.ndarray | None = None) -> np.ndarray:
        """(n_elem, 36) element coordinate vectors of the global vector q (default: the reference)."""
        q = self.nodes.reshape(-1) if q is None else np.asarray(q)
        return q[self.element_dofs()]

    def normal_alignment(self, points: int = 8) -> np.ndarray:
        """(n_elem,) the smallest cosine, over a ``points`` x ``points`` Gauss grid of each element, between
        the reference normal r_x x r_y there and the element's mean normal (the average of the unit normals
        over the grid). Positive everywhere: no fold. Zero or negative: the reference surface folds inside
        the element (its normal turns over; sqrt(det A) stays positive, so nothing else notices)."""
        from ..element.quadrature import gauss_1d
        from ..element.shape import gradient_scale, reference_shape

        g, _ = gauss_1d(points)
        xi, eta = (v.reshape(-1) for v in np.meshgrid(g, g, indexing="ij"))
        a, b = self.size[:, 0], self.size[:, 1]
        scale = np.stack([gradient_scale(ai, bi) for ai, bi in zip(a, b)])  # (n_elem, 12)
        e0 = self.element_coordinates().reshape(self.n_elements, 12, 3) * scale[:, :, None]
        rx = np.einsum("gk,ekc->egc", reference_shape(xi, eta, 1, 0), e0) / a[:, None, None]
        ry = np.einsum("gk,ekc->egc", reference_shape(xi, eta, 0, 1), e0) / b[:, None, None]
        n = np.cross(rx, ry)
        n /= np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-300)
        mean = n.mean(axis=1)
        mean /= np.maximum(np.linalg.norm(mean, axis=-1, keepdims=True), 1e-300)
        return np.einsum("egc,ec->eg", n, mean).min(axis=1)
