"""VTK XML output (pure numpy): element surfaces as ``.vtu`` unstructured grids, time series as ``.pvd``.

Each thin-plate element is sampled on an (s + 1) x (s + 1) grid of local coordinates (s = subdivisions),
positions r = S(x, y) e from the shape functions (element/shape.py, paper Eq. 15), and written as s^2
quadrilaterals (VTK_QUAD); points are not merged across elements. Point data: ``displacement``
(r(q) - r(e0)), ``normal`` (unit r_x x r_y, outward on a blade) and any caller fields; cell data:
``element`` and, on a blade, ``skin``. Files are written to a temporary file beside the target and
moved into place with os.replace (io/results.py), so a reader never sees half a file.
"""
from __future__ import annotations

import base64
import os
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from ..element.shape import gradient_scale, reference_shape
from ..errors import InputError, check_int
from .results import _atomic_write_bytes as _atomic_write

VTK_QUAD = 9


def _data_array(name: str, values: np.ndarray, vtk_type: str) -> str:
    """Inline base64 DataArray (UInt64 byte-count header)."""
    dtype = {"Float64": "<f8", "Int64": "<i8", "UInt8": "u1"}[vtk_type]
    arr = np.ascontiguousarray(values, dtype=dtype)
    ncomp = 1 if arr.ndim == 1 else arr.shape[1]
    raw = arr.tobytes()
    payload = base64.b64encode(np.array([len(raw)], dtype="<u8").tobytes() + raw).decode("ascii")
    return (f'<DataArray type="{vtk_type}" Name={quoteattr(name)} NumberOfComponents="{ncomp}" '
            f'format="binary">{payload}</DataArray>')


def sample_surface(mesh, q=None, subdivisions: int = 4, fields=None):
    """Sample every element on an (s + 1)^2 local grid.

    Parameters
    ----------
    mesh : Mesh
    q : (n_dofs,) float, optional
        Nodal coordinates (default: the reference e0).
    subdivisions : int
        s, quads per element edge.
    fields : dict of name -> (n_dofs,) float, optional
        Further nodal-coordinate vectors (velocity, mode shape, ...) interpolated like q.

    Returns
    -------
    points (n_elem (s+1)^2, 3), reference points (same), normals (same), fields {name: (n, 3)}.
    """
    s = check_int("output.vtk_subdivisions", subdivisions, 1, 64)
    t = np.linspace(0.0, 1.0, s + 1)
    xi, eta = (v.reshape(-1) for v in np.meshgrid(t, t, indexing="xy"))  # x fastest
    e_ref = mesh.element_coordinates()
    e_cur = e_ref if q is None else mesh.element_coordinates(np.asarray(q, dtype=float))
    extra = {k: mesh.element_coordinates(np.asarray(v, dtype=float)) for k, v in (fields or {}).items()}
    pts, ref, nrm = [], [], []
    out = {k: [] for k in extra}
    # the normalised shape functions on the grid, once; per element only the factors [1, a, b] and 1/a, 1/b
    N_hat, Nx_hat, Ny_hat = (reference_shape(xi, eta, dx, dy) for dx, dy in ((0, 0), (1, 0), (0, 1)))
    for e in range(mesh.n_elements):
        a, b = mesh.size[e]
        scale = gradient_scale(a, b)
        N, Nx, Ny = N_hat * scale, Nx_hat * (scale / a), Ny_hat * (scale / b)  # (n_grid, 12)
        ec = e_cur[e].reshape(12, 3)
        pts.append(N @ ec)
        ref.append(N @ e_ref[e].reshape(12, 3))
        n = np.cross(Nx @ ec, Ny @ ec)
        nrm.append(n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300))
        for k, v in extra.items():
            out[k].append(N @ v[e].reshape(12, 3))
    return (np.concatenate(pts), np.concatenate(ref), np.concatenate(nrm),
            {k: np.concatenate(v) for k, v in out.items()})


def write_surface_vtu(path, mesh, q=None, subdivisions: int = 4, point_data=None, cell_data=None) -> Path:
    """Write the sampled element surfaces of ``mesh`` at configuration ``q`` to a ``.vtu`` file.

    Parameters
    ----------
    path : str or Path
    mesh : Mesh
    q : (n_dofs,) float, optional
        Current nodal coordinates, m (default: the reference configuration).
    subdivisions : int
        Quads per element edge (1 .. 64).
    point_data : dict, optional
        name -> array. A (n_dofs,) array is a nodal-coordinate field (velocity, mode shape) sampled with
        the shape functions; a (n_points,) or (n_points, k) array is written as given, n_points =
        n_elem (s + 1)^2 in element order, x fastest.
    cell_data : dict, optional
        name -> (n_elem,) or (n_elem, k) array, repeated on each element's s^2 quads.

    Returns
    -------
    Path of the written file.
    """
    path = Path(path)
    s = check_int("output.vtk_subdivisions", subdivisions, 1, 64)
    point_data = dict(point_data or {})
    nodal = {k: v for k, v in point_data.items() if np.ndim(v) == 1 and np.size(v) == mesh.n_dofs}
    pts, ref, nrm, sampled = sample_surface(mesh, q, s, nodal)
    n_grid = (s + 1) ** 2
    n_pts = len(pts)

    # connectivity of the s x s quads of one element, then offset per element
    g = np.arange(n_grid).reshape(s + 1, s + 1)  # [row = y, col = x]
    quad = np.stack([g[:-1, :-1], g[:-1, 1:], g[1:, 1:], g[1:, :-1]], axis=-1).reshape(-1, 4)
    conn = (quad[None, :, :] + n_grid * np.arange(mesh.n_elements)[:, None, None]).reshape(-1, 4)
    n_cells = len(conn)

    pdata = [_data_array("displacement", pts - ref, "Float64"), _data_array("normal", nrm, "Float64")]
    for k, v in point_data.items():
        arr = sampled[k] if k in sampled else np.asarray(v, dtype=float)
        if arr.shape[0] != n_pts:
            raise InputError(f"point_data[{k!r}] has {arr.shape[0]} rows; expected {n_pts} sample points "
                             f"or a nodal-coordinate vector of {mesh.n_dofs}")
        pdata.append(_data_array(k, arr, "Float64"))
    per_elem = s * s
    cdata = [_data_array("element", np.repeat(np.arange(mesh.n_elements), per_elem), "Int64")]
    if "skin" in mesh.info:
        cdata.append(_data_array("skin", np.repeat(np.asarray(mesh.info["skin"]), per_elem), "Int64"))
    for k, v in (cell_data or {}).items():
        arr = np.asarray(v)
        if arr.shape[0] != mesh.n_elements:
            raise InputError(f"cell_data[{k!r}] has {arr.shape[0]} rows; expected {mesh.n_elements} elements")
        cdata.append(_data_array(k, np.repeat(arr, per_elem, axis=0), "Float64"))

    xml = "\n".join([
        '<?xml version="1.0"?>',
        '<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">',
        "<UnstructuredGrid>",
        f'<Piece NumberOfPoints="{n_pts}" NumberOfCells="{n_cells}">',
        "<PointData>", *pdata, "</PointData>",
        "<CellData>", *cdata, "</CellData>",
        "<Points>", _data_array("Points", pts, "Float64"), "</Points>",
        "<Cells>",
        _data_array("connectivity", conn.reshape(-1), "Int64"),
        _data_array("offsets", 4 * np.arange(1, n_cells + 1), "Int64"),
        _data_array("types", np.full(n_cells, VTK_QUAD), "UInt8"),
        "</Cells>",
        "</Piece>", "</UnstructuredGrid>", "</VTKFile>", "",
    ])
    _atomic_write(path, xml.encode("ascii"))
    return path


def write_pvd(path, entries) -> Path:
    """Write a ParaView collection of a time series.

    Parameters
    ----------
    path : str or Path
        The ``.pvd`` file.
    entries : iterable of (time, vtu_path)
        Time in s and the ``.vtu`` file of that time; stored relative to the ``.pvd``'s folder.
    """
    path = Path(path)
    rows = []
    for time, file in entries:
        rel = os.path.relpath(Path(file).resolve(), path.parent.resolve())
        rows.append(f'<DataSet timestep="{float(time)!r}" group="" part="0" file={quoteattr(rel)}/>')
    xml = "\n".join(['<?xml version="1.0"?>', '<VTKFile type="Collection" version="1.0" byte_order="LittleEndian">',
                     "<Collection>", *rows, "</Collection>", "</VTKFile>", ""])
    _atomic_write(path, xml.encode("utf-8"))
    return path


def write_mode_shapes(folder, mesh, q_reference, shapes, frequencies_hz, subdivisions: int = 4) -> Path:
    """One ``mode_NN.vtu`` per mode at the reference configuration, and ``modes.pvd`` listing them.

    Parameters
    ----------
    folder : str or Path
    mesh : Mesh
    q_reference : (n_dofs,) float
        Configuration the modes are taken about, m.
    shapes : (n_modes, n_dofs) float
        Mode shapes as full nodal-coordinate vectors; written as point data ``mode_shape`` (sampled with
        the shape functions; ParaView's "Warp By Vector" animates them).
    frequencies_hz : (n_modes,) float
        Written as cell data ``frequency_hz``; the ``.pvd`` uses the mode number as its "time".

    Returns
    -------
    Path of the ``.pvd`` file.
    """
    folder = Path(folder)
    shapes = np.atleast_2d(np.asarray(shapes, dtype=float))
    freqs = np.asarray(frequencies_hz, dtype=float).reshape(-1)
    if shapes.shape[0] != freqs.size or shapes.shape[1] != mesh.n_dofs:
        raise InputError(f"mode shapes of shape {shapes.shape} do not match {freqs.size} frequencies and "
                         f"{mesh.n_dofs} nodal coordinates")
    entries = []
    for i, (shape, f) in enumerate(zip(shapes, freqs)):
        path = write_surface_vtu(folder / f"mode_{i + 1:02d}.vtu", mesh, q_reference, subdivisions,
                                 point_data={"mode_shape": shape},
                                 cell_data={"frequency_hz": np.full(mesh.n_elements, f)})
        entries.append((i + 1, path))
    return write_pvd(folder / "modes.pvd", entries)
