"""The figure of a sweep (matplotlib, Agg, imported lazily): its key numbers over one or two varied keys.

One varied key: one panel per kind of result, the natural frequencies (one curve per mode) and the
transverse tip displacements u_z (one curve per named point), against the key. Two varied keys: one panel
per quantity (the lowest frequencies, or u_z of the named points), the first key along x and one curve
per value of the second. Non-numeric values (``section_model = "fit"``) are placed evenly and labelled.
"""
from __future__ import annotations

from pathlib import Path

from .plots import _figure, _save

DONE = ("ok", "limit_point", "not_converged", "failed")


def _number(v):
    if isinstance(v, bool):
        return None
    try:
        return float(v)
    except (TypeError, ValueError):
        return None


def _axis(values):
    """x positions and tick labels of the values of a key (numbers as they are, others evenly)."""
    if all(_number(v) is not None for v in values):
        return {str(v): _number(v) for v in values}, None
    uniq = list(dict.fromkeys(str(v) for v in values))
    return {str(v): float(uniq.index(str(v))) for v in values}, uniq


def plot_sweep(keys, rows, path, max_modes: int = 6, title: str = "") -> Path:
    """Draw the finished rows of ``sweep.csv`` (dicts of :func:`ancf_taichi.analyses.sweep.table_rows`)
    over the one or two varied ``keys``; frequencies in Hz, displacements in m.

    Raises ValueError when there is nothing to draw (no finished row with a number)."""
    if not 1 <= len(keys) <= 2:
        raise ValueError(f"a sweep plot is over one or two varied keys, not {len(keys)}")
    rows = [r for r in rows if r.get("status") in DONE]
    if not rows:
        raise ValueError("no finished case")
    freq = [c for c in rows[0] if c.startswith("f") and c.endswith("_hz")][:max_modes]
    tips = [c for c in rows[0] if c.endswith("_uz")]
    have = lambda c: any(_number(r.get(c)) is not None for r in rows)  # noqa: E731
    freq, tips = [c for c in freq if have(c)], [c for c in tips if have(c)]
    if not freq and not tips:
        raise ValueError("no frequency or tip displacement among the finished cases")
    xkey = keys[0]
    xpos, xlabels = _axis([r[xkey] for r in rows])
    if len(keys) == 1:
        panels = [(cols, label) for cols, label in ((freq, "frequency (Hz)"), (tips, "u_z (m)")) if cols]
        series = {None: rows}
    else:
        panels = [([c], c.replace("_hz", " (Hz)").replace("_uz", " u_z (m)")) for c in (freq[:3] or tips)]
        series = {}
        for r in rows:
            series.setdefault(str(r[keys[1]]), []).append(r)
    fig = _figure(figsize=(5.2 * len(panels), 3.8))
    axes = fig.subplots(1, len(panels), squeeze=False)
    for ax, (cols, ylabel) in zip(axes[0], panels):
        for sval, srows in series.items():
            srows = sorted(srows, key=lambda r: xpos[str(r[xkey])])
            x = [xpos[str(r[xkey])] for r in srows]
            for c in cols:
                y = [_number(r.get(c)) for r in srows]
                pts = [(a, b) for a, b in zip(x, y) if b is not None]
                if not pts:
                    continue
                label = c.removesuffix("_hz").removesuffix("_uz") if sval is None else f"{keys[1]} = {sval}"
                ax.plot(*zip(*pts), "o-", ms=4, label=label)
        ax.set_xlabel(xkey)
        ax.set_ylabel(ylabel)
        if xlabels is not None:
            ax.set_xticks(range(len(xlabels)), xlabels)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(title or f"sweep over {' and '.join(keys)}", fontsize=10)
    return _save(fig, Path(path))
