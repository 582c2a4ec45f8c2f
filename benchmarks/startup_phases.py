#!/usr/bin/env python
"""Where a fresh process's start-up goes (issue 17): cumulative seconds from the interpreter's start to
each phase of getting the default case ready to integrate (warm Taichi cache assumed; run it twice on a
fresh machine). Phases: numpy, scipy, ``import taichi``, ``ti.init``, the package's imports, the mesh,
the model (bonded junction included), the first force (plate and junction kernels: Taichi's front end,
code generation from the cached bitcode, one run), the first stiffness (the tangent kernels likewise;
below 32 elements the force kernels on perturbed element copies), and the same instant counted from the
process's start.

Usage::

    python benchmarks/startup_phases.py
"""
import time

T0 = time.perf_counter()
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def mark(what: str) -> None:
    print(f"{time.perf_counter() - T0:7.3f} s  {what}", flush=True)


import ancf_taichi  # noqa: E402,F401  (as the CLI: the package first; it installs the front-end hook)

import numpy as np  # noqa: E402,F401

mark("numpy")
import scipy.linalg  # noqa: E402,F401
import scipy.sparse  # noqa: E402,F401

mark("scipy")
import taichi  # noqa: E402,F401

mark("import taichi")
from ancf_taichi.runtime import init_taichi  # noqa: E402

init_taichi("cpu", "f64", cpu_max_num_threads=2)
mark("ti.init")
from ancf_taichi.config import default_case  # noqa: E402
from ancf_taichi.geometry.blade import blade_mesh  # noqa: E402
from ancf_taichi.model import Model  # noqa: E402

mark("ancf_taichi imports")
case = default_case()
mesh = blade_mesh(case.geometry)
mark("mesh")
model = Model(mesh, case.material, case.loads, case.solver.gauss, junction=case.geometry.junction)
mark("model")
model.elastic_force_full(model.q0_full * 1.0001)
mark("first force (front end, code generation, run)")
model.stiffness(model.q0)
mark("first stiffness (the tangent kernels likewise)")


def process_age():
    """Seconds since this process was started (Linux /proc, 10 ms resolution): the interpreter's own
    start-up (site, the editable install's finder), which the marks above leave out, included."""
    import os

    try:
        with open("/proc/self/stat") as f:
            start_ticks = int(f.read().rsplit(")", 1)[1].split()[19])
        with open("/proc/uptime") as f:
            uptime = float(f.read().split()[0])
        return uptime - start_ticks / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return None


age = process_age()
if age is not None:
    print(f"{age:7.2f} s  ready, from the process's start (interpreter included; +-0.02 s)", flush=True)
