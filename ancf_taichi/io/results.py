"""Result files, written atomically so that a run stopped at any moment leaves readable results.

Every file is written to a temporary name in the same folder and moved into place with ``os.replace``,
which is atomic on POSIX file systems: a reader sees the old complete file or the new complete file.

Files of an analysis folder (keys documented in the README, "Results"):

* ``summary.json``   - the analysis' summary (mass, tip displacements, root reaction, frequencies, solver
  statistics, energies, wall times, status);
* ``tip_history.csv`` - time histories of the named points (transient runs);
* ``states.npz``     - nodal coordinates at the output times (compressed);
* ``checkpoint.npz`` - integrator state from which ``--resume`` continues;
* ``vtk/``           - ``*.vtu`` surfaces and a ``*.pvd`` series for ParaView.
"""
from __future__ import annotations

import csv
import io
import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np


def _atomic_write_bytes(path: Path, data: bytes) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        x = float(obj)
        return x if math.isfinite(x) else None
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.bool_,)):
        return bool(obj)
    return obj


def write_json(path, obj) -> None:
    """Write ``obj`` as indented JSON (numpy values converted; NaN/inf become null)."""
    _atomic_write_bytes(Path(path), (json.dumps(_jsonable(obj), indent=2) + "\n").encode())


def read_json(path):
    return json.loads(Path(path).read_text())


def write_csv(path, header, rows) -> None:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for row in rows:
        w.writerow([f"{v:.10g}" if isinstance(v, (float, np.floating)) else v for v in row])
    _atomic_write_bytes(Path(path), buf.getvalue().encode())


def write_npz(path, **arrays) -> None:
    """Arrays to an .npz, atomically. Uncompressed: a transient run rewrites its states and checkpoint
    at every checkpoint, and zlib on them took a sixth of a 128-section run (docs/performance.md)."""
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    _atomic_write_bytes(Path(path), buf.getvalue())


def read_npz(path) -> dict:
    with np.load(path, allow_pickle=False) as data:
        return {k: data[k] for k in data.files}
