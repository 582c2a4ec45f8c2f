"""The IEA 22-MW reference blade (three shear webs) from its windIO file as a composite ANCF shell: mass
per length against the file, first six modes against the cross-check beam, convergence table
(examples/iea15_blade.py with ``--turbine iea22``; case examples/cases/iea22_blade.toml).

    python examples/iea22_blade.py --out docs/figures [--grid 20x32,30x32,40x32,60x32]
"""
from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from iea15_blade import main  # noqa: E402

if __name__ == "__main__":
    raise SystemExit(main(["--turbine", "iea22", *sys.argv[1:]]))
