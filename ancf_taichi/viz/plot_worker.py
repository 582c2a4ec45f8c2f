"""A figure drawn by a second process that imported matplotlib while the first one worked (issue 17).

matplotlib's import and first figure cost a small run about as much as its integration (0.5-0.8 s of
import on the 2-core machine, docs/performance.md "Third round"). :meth:`PlotWorker.prestart` (the CLI's
``run`` verb, right after it has read the case) or :meth:`PlotWorker.start` (a transient run about to
integrate) spawns ``python -m ancf_taichi.viz.plot_worker``; the child imports matplotlib at once, on the
other core, and then waits on its standard input for one request: the path of an ``.npz`` with the
figure's arrays and a JSON line naming the figure function of :mod:`ancf_taichi.viz.plots` and its keyword
arguments. It draws, writes the PNG atomically (plots._save), answers ``ok`` and exits.

:meth:`PlotWorker.submit` sends the request and returns (a transient run then writes its result files
while the worker draws), :meth:`PlotWorker.result` waits for the figure; :meth:`PlotWorker.draw` is the
two in turn. If the worker is gone, answers anything else or takes longer than ``timeout`` seconds, the
figure is drawn in this process instead, so a figure is never lost to the worker. The child runs in its
own session (a Ctrl-C in the terminal interrupts the run, not the worker) and exits when its standard
input closes, i.e. when the parent ends or dies.
"""
from __future__ import annotations

import json
import logging
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

log = logging.getLogger(__name__)

#: figure functions of viz/plots.py a worker may be asked for
FIGURES = ("plot_tip_history",)


_PRESTARTED: list = []  # a worker spawned early by the CLI (prestart), handed to the next start()


class PlotWorker:
    """Handle of one worker process; :meth:`draw` (or :meth:`submit` and :meth:`result`) once."""

    def __init__(self, proc: subprocess.Popen | None):
        self.proc = proc
        self._request = None
        self.drawn_by = None  # "worker" or "process" once the figure is drawn

    @classmethod
    def prestart(cls) -> None:
        """Spawn a worker now for the next :meth:`start` (the CLI calls this right after reading the
        case, so that matplotlib's import overlaps Taichi's import, ``ti.init`` and the kernels' first
        calls as well as the integration)."""
        if not _PRESTARTED:
            _PRESTARTED.append(cls._spawn())

    @classmethod
    def start(cls) -> "PlotWorker":
        """The prestarted worker, or a new one (or a handle that draws in-process: on one core, where
        it cannot gain, or if it cannot be spawned)."""
        while _PRESTARTED:
            worker = _PRESTARTED.pop()
            if worker.proc is not None and worker.proc.poll() is None:
                return worker
        return cls._spawn()

    @classmethod
    def _spawn(cls) -> "PlotWorker":
        if (os.cpu_count() or 1) < 2:
            return cls(None)
        root = str(Path(__file__).resolve().parents[2])  # the folder holding the ancf_taichi package
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join([root] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
        env.setdefault("MPLBACKEND", "Agg")
        try:
            proc = subprocess.Popen([sys.executable, "-m", "ancf_taichi.viz.plot_worker"], stdin=subprocess.PIPE,
                                    stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, env=env, text=True,
                                    start_new_session=True)
        except OSError as exc:
            log.debug("plot worker not started (%s); figures drawn in-process", exc)
            proc = None
        return cls(proc)

    def draw(self, figure: str, arrays: dict, path, timeout: float = 120.0, **kwargs) -> Path:
        """Draw ``figure`` (a name in FIGURES) with the numpy ``arrays`` and JSON-able ``kwargs`` into
        ``path``; in-process when the worker fails. (:meth:`submit` then :meth:`result`.)"""
        self.submit(figure, arrays, path, **kwargs)
        return self.result(timeout)

    def submit(self, figure: str, arrays: dict, path, **kwargs) -> None:
        """Send the request and return at once: the caller works on (writes its other files) while the
        worker draws; :meth:`result` collects the figure."""
        if figure not in FIGURES:
            raise ValueError(f"figure {figure!r} is not one of {FIGURES}")
        path = Path(path)
        self._request = (figure, arrays, path, kwargs, None)
        if self.proc is None or self.proc.poll() is not None:
            return
        fd, npz = tempfile.mkstemp(prefix=".plot_request.", suffix=".npz", dir=path.parent)
        os.close(fd)
        self._request = (figure, arrays, path, kwargs, npz)
        try:
            np.savez(npz, **arrays)
            request = {"figure": figure, "npz": npz, "path": str(path), "kwargs": kwargs}
            self.proc.stdin.write(json.dumps(request) + "\n")
            self.proc.stdin.flush()  # the worker reads it now; communicate() closes the pipe
        except (OSError, ValueError) as exc:
            log.debug("plot worker failed (%s); drawing in-process", exc)
            self.close()

    def result(self, timeout: float = 120.0) -> Path:
        """The path of the submitted figure, waiting up to ``timeout`` seconds for the worker; drawn in
        this process if the worker is gone, answers anything else or takes longer."""
        figure, arrays, path, kwargs, npz = self._request
        try:
            if self.proc is not None:
                try:
                    answer, _ = self.proc.communicate(timeout=timeout)
                    self.proc = None  # communicate waited for its exit
                    if answer.strip() == "ok" and path.exists():
                        self.drawn_by = "worker"
                        return path
                    log.debug("plot worker answered %r; drawing in-process", answer.strip()[-200:])
                except (OSError, ValueError, subprocess.TimeoutExpired) as exc:
                    log.debug("plot worker failed (%s); drawing in-process", exc)
        finally:
            if npz is not None:
                Path(npz).unlink(missing_ok=True)
        self.close()
        from . import plots

        self.drawn_by = "process"
        return getattr(plots, figure)(**_unpack(arrays), path=path, **kwargs)

    def close(self):
        """End the worker if it still runs (its stdin closed; killed if it does not go)."""
        proc, self.proc = self.proc, None
        if proc is None or proc.poll() is not None:
            return
        try:
            proc.kill()
            proc.wait(timeout=5)
        except (OSError, subprocess.TimeoutExpired):  # pragma: no cover - nothing more to do
            pass


def tip_history_arrays(t, displacements: dict) -> dict:
    """The arrays of plots.plot_tip_history's (t, displacements) as flat npz entries."""
    out = {"t": np.asarray(t, float)}
    for i, (name, u) in enumerate(displacements.items()):
        out[f"u{i}"] = np.asarray(u, float)
        out[f"name{i}"] = np.array(name)
    return out


def _unpack(arrays) -> dict:
    """npz entries -> plot_tip_history's t and displacements."""
    names = sorted((k for k in arrays if k.startswith("name")), key=lambda k: int(k[4:]))
    return {"t": np.asarray(arrays["t"]),
            "displacements": {str(arrays[k]): np.asarray(arrays["u" + k[4:]]) for k in names}}


def main() -> int:
    """The worker: import matplotlib, wait for one request on stdin, draw it, answer ``ok``."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: F401  (the import is the point)
    from matplotlib.figure import Figure  # noqa: F401

    from . import plots

    line = sys.stdin.readline()
    if not line:  # the parent ended without a figure
        return 0
    try:
        req = json.loads(line)
        if req["figure"] not in FIGURES:
            raise ValueError(f"unknown figure {req['figure']!r}")
        with np.load(req["npz"]) as data:
            arrays = {k: data[k] for k in data.files}
        getattr(plots, req["figure"])(**_unpack(arrays), path=req["path"], **req["kwargs"])
    except Exception as exc:  # the parent draws it itself; say why
        print(f"error: {type(exc).__name__}: {exc}", flush=True)
        return 1
    print("ok", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
