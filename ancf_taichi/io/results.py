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

import contextlib
import csv
import io
import json
import math
import os
import signal
import tempfile
import threading
import zipfile
from pathlib import Path

import numpy as np

from ..errors import OutputError


def _process_umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


#: mode of the result files: what open() would give (0o666 less the umask); tempfile.mkstemp alone makes
#: them 0o600, unreadable to the other users of a shared results folder
FILE_MODE = 0o666 & ~_process_umask()


def _os_reason(exc: OSError) -> str:
    return exc.strerror or str(exc)


def check_folder(path, what: str = "output folder (--out, output.dir)") -> Path:
    """Refuse, creating nothing, a folder path that is a file, lies under a file or under a folder this
    process may not write in; :func:`prepare_folder` later makes it and tries a write."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise OutputError(f"{what} {str(path)!r} is a file, not a folder")
    parent = path
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise OutputError(f"{what} {str(path)!r} cannot be created: {str(parent)!r} is a file")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(f"{what} {str(path)!r}: {str(parent)!r} is not writable")
    return path


def prepare_folder(path, what: str = "output folder (--out, output.dir)") -> Path:
    """Create the folder ``path`` (and its parents) and check that a file can be written in it.

    Raises :class:`~ancf_taichi.errors.OutputError` naming the folder when it is a file, lies under a
    file, cannot be created (a read-only or virtual file system such as /proc) or is not writable, before
    anything is written: no parent folder is created when the first existing one is a file.
    """
    path = check_folder(path, what)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"{what} {str(path)!r} cannot be created: {_os_reason(exc)}") from None
    try:
        fd, probe = tempfile.mkstemp(prefix=".write_test.", dir=path)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise OutputError(f"{what} {str(path)!r} is not writable: {_os_reason(exc)}") from None
    return path


def _atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file and ``os.replace``; a file-system failure
    (full disk, read-only folder) is an :class:`~ancf_taichi.errors.OutputError` naming ``path``, and
    the file already there, if any, is left as it was."""
    path = Path(path)
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        os.fchmod(fd, FILE_MODE)
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException as exc:
        if tmp is not None and os.path.exists(tmp):
            os.unlink(tmp)
        if isinstance(exc, OSError):
            raise OutputError(f"cannot write {str(path)!r}: {_os_reason(exc)}") from None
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


@contextlib.contextmanager
def interrupts_deferred():
    """Hold SIGINT and SIGTERM while a set of result files is written; a signal that arrived meanwhile is
    raised again, to its own handler, when the block ends.

    An interrupt inside ``np.savez`` (a checkpoint of a long run) otherwise surfaces as zipfile's
    ValueError ("Can't close the ZIP file while there is an open writing handle"), which hides the
    KeyboardInterrupt from the run's Ctrl-C handling: it ended with a traceback and exit status 1, not
    "interrupted" and 130 (tests/test_transient_run.py, once in a clean-clone CI run). Signals ignored
    (SIG_IGN) stay ignored; off the main thread (Dask workers) nothing is held: Python delivers signals
    there only.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    held = []
    old = {}
    for sig in (signal.SIGINT, signal.SIGTERM):
        handler = signal.getsignal(sig)
        if handler is not signal.SIG_IGN:
            old[sig] = signal.SIG_DFL if handler is None else handler
            signal.signal(sig, lambda signum, frame: held.append(signum))
    try:
        yield
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)
    for sig in dict.fromkeys(held):
        signal.raise_signal(sig)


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
    """The arrays of an .npz file; a missing, unreadable or damaged file (or one holding pickled objects,
    which are never loaded) is an :class:`~ancf_taichi.errors.OutputError` naming the path."""
    try:
        with np.load(path, allow_pickle=False) as data:
            if not hasattr(data, "files"):
                raise ValueError("a single .npy array, not an .npz archive")
            return {k: data[k] for k in data.files}
    except OSError as exc:
        raise OutputError(f"cannot read {str(path)!r}: {_os_reason(exc)}") from None
    except (ValueError, EOFError, KeyError, zipfile.BadZipFile) as exc:
        raise OutputError(f"{str(path)!r} is not a readable NumPy .npz file (damaged, or written by "
                          f"another program): {exc}") from None
