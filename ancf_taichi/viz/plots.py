"""Result figures (matplotlib, Agg, imported lazily): tip histories and load-deflection curves.

Figures are made with matplotlib's object interface (``Figure`` drawn by the Agg canvas), not pyplot:
pyplot's import (its backend machinery) took about as long as the rest of a small run's figure work,
and nothing here is shown on screen.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np


def _figure(**kwargs):
    """A matplotlib Figure on an Agg canvas (kwargs: Figure's, e.g. figsize)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(**kwargs)
    FigureCanvasAgg(fig)
    return fig


def _save(fig, path) -> Path:
    import os
    import tempfile

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=".png", dir=path.parent)
    os.close(fd)
    fig.savefig(tmp, dpi=110, bbox_inches="tight")
    os.replace(tmp, path)
    return path


def plot_tip_history(t, displacements: dict, path, component: int = 2, title: str = "",
                     extra: dict | None = None) -> Path:
    """Transverse deflection of named points against time (paper Figs 19, 21, 24, 26 format).

    displacements : name -> (n_t, 3) displacement history, m; ``component`` picks u_x, u_y or u_z.
    extra : label -> (t, u) further curves (e.g. a reference code), drawn dashed.
    """
    fig = _figure(figsize=(7, 4))
    ax = fig.subplots()
    for name, u in displacements.items():
        ax.plot(t, np.asarray(u)[:, component], label=name)
    for label, (te, ue) in (extra or {}).items():
        ax.plot(te, ue, "--", label=label)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(f"u_{'xyz'[component]} (m)")
    ax.set_title(title or "transverse deflection of the tip points")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path)


def plot_load_path(load_factors, displacements: dict, path, component: int = 2, title: str = "") -> Path:
    """Load factor against the displacement of each named point."""
    fig = _figure(figsize=(6, 4))
    ax = fig.subplots()
    for name, u in displacements.items():
        ax.plot(np.asarray(u)[:, component], load_factors, ".-", label=name)
    ax.set_xlabel(f"u_{'xyz'[component]} (m)")
    ax.set_ylabel("load factor")
    ax.set_title(title or "load-deflection path")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path)
