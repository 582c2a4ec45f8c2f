#!/usr/bin/env python
"""Tip histories of windIO-blade transients side by side (issue 15): the flapwise (u_x) and edgewise
(u_y) displacement of one tip point from each run's ``tip_history.csv``, with the linear static tip.

Each ``--run LABEL=PATH`` is a ``tip_history.csv`` written by ``ancf-blade run`` or
``benchmarks/windio_blade.py`` (columns ``t, <point>_ux, <point>_uy, <point>_uz, ...``). Prints, for each
run, the mean, minimum and maximum of the flapwise tip over the history and its value at the end.

Usage::

    python benchmarks/windio_transient_figure.py --point tip_te \\
        --run "40 x 32, undamped=benchmarks/results/windio_blade_40x32_10s_tip_history.csv" \\
        --run "200 x 64 bonded, b = 2.5e-3 s=DIR/transient/tip_history.csv" \\
        --static -0.0725 --out docs/figures/iea15_transient_10s_damped.png
"""
import argparse
import sys
from pathlib import Path

import numpy as np


def read_history(path: Path, point: str):
    """(t, u_x, u_y) of ``point`` from a tip_history.csv."""
    with open(path) as fh:
        names = fh.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    try:
        ix, iy = names.index(f"{point}_ux"), names.index(f"{point}_uy")
    except ValueError:
        sys.exit(f"--point {point!r}: {path} has the columns {', '.join(names)}")
    return data[:, 0], data[:, ix], data[:, iy]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run", action="append", required=True, metavar="LABEL=PATH")
    ap.add_argument("--point", default="tip_te")
    ap.add_argument("--static", type=float, default=None, help="the linear static flapwise tip (m), drawn dashed")
    ap.add_argument("--title", default="IEA-15-240-RWT under gravity applied suddenly")
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args(argv)

    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9.0, 6.0))
    FigureCanvasAgg(fig)
    ax_f, ax_e = fig.subplots(2, 1, sharex=True)
    print(f"{'run':>32} | {'mean u_x':>9} | {'min u_x':>9} | {'max u_x':>9} | {'end u_x':>9} (m)")
    for spec in args.run:
        label, _, path = spec.rpartition("=")
        if not label:
            sys.exit(f"--run {spec!r}: expected LABEL=PATH")
        t, ux, uy = read_history(Path(path), args.point)
        ax_f.plot(t, ux, lw=1.0, label=label)
        ax_e.plot(t, uy, lw=1.0, label=label)
        print(f"{label:>32} | {ux.mean():9.5f} | {ux.min():9.5f} | {ux.max():9.5f} | {ux[-1]:9.5f}")
    if args.static is not None:
        ax_f.axhline(args.static, color="k", ls="--", lw=0.8, label=f"linear static ({args.static:.4f} m)")
    ax_f.set_ylabel(f"{args.point} u_x, flapwise (m)")
    ax_e.set_ylabel(f"{args.point} u_y, edgewise (m)")
    ax_e.set_xlabel("t (s)")
    ax_f.set_title(args.title)
    for ax in (ax_f, ax_e):
        ax.grid(True, lw=0.3)
    handles, labels = ax_f.get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=8, loc="lower center", ncol=2, frameon=False)  # below the curves
    fig.tight_layout(rect=(0.0, 0.07, 1.0, 1.0))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.out.with_name(args.out.name + ".tmp.png")
    fig.savefig(tmp, dpi=120)
    tmp.replace(args.out)  # atomic: a reader never sees half a figure
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
