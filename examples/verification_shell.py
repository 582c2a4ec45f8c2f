"""Verification on a curved shell (docs/verification.md Sec. 1.4): the cylindrical panel with shear
diaphragms on its four edges, 1 m along the axis and 0.6 m of arc on R = 2 m.

1. Isotropic aluminium, h = 4 mm (R / h = 500): ANCF and CalculiX S8R frequencies against the
   Donnell-Mushtari closed form (tests/reference_solutions.py), over the mesh.
2. The IEA-15 blade's outboard skin laminate (1 mm gelcoat, two 1.3 mm triax plies, the outer surface
   meshed, plies inward): ANCF against CalculiX composite S8R with the plies' transverse shear moduli
   and with them times 100 (``--transverse-shear rigid`` of the blade cross-check), over the mesh.
3. A laminate jump: half the arc that skin, half a 34 mm glass-UD laminate (a spar cap's edge), the
   outer surface meshed on both: ANCF against CalculiX, over the mesh.

    python examples/verification_shell.py [--quick]

Prints markdown tables. CalculiX rows need ``ccx`` on the PATH (skipped otherwise).
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
import reference_solutions as ref  # noqa: E402

L, R, ANGLE = 1.0, 2.0, 0.3


def ancf_frequencies(nx, material=None, laminate=None, count=6):
    from ancf_taichi.config import MaterialConfig
    from ancf_taichi.geometry.panel import cylindrical_panel_mesh, shear_diaphragm_basis
    from ancf_taichi.materials.skin import LaminatedSkin
    from ancf_taichi.model import Model
    from ancf_taichi.solvers.modal import natural_modes

    mesh = cylindrical_panel_mesh(L, R, ANGLE, nx, nx)
    if laminate is not None and not isinstance(laminate, list):
        laminate = [laminate] * mesh.n_elements
    section = None if laminate is None else LaminatedSkin(mesh, laminate).shell_section()
    model = Model(mesh, material or MaterialConfig(), gauss=5, section=section)
    Z = shear_diaphragm_basis(mesh)
    K = (Z.T @ model.stiffness(model.q0) @ Z).tocsr()
    M = (Z.T @ model.mass() @ Z).tocsr()
    return natural_modes(0.5 * (K + K.T), 0.5 * (M + M.T), count)[0]


def ccx_frequencies(nx, laminate, shear="file", count=6):
    from ancf_taichi.io import calculix as cx
    from ancf_taichi.io.calculix_panel import panel_deck

    with tempfile.TemporaryDirectory() as tmp:
        deck = Path(tmp) / "panel.inp"
        deck.write_text(panel_deck(L, R, ANGLE, nx, nx, laminate, n_modes=count + 2, transverse_shear=shear))
        cx.run_ccx(deck, threads=1, timeout=600)
        return cx.read_dat(deck.with_suffix(".dat")).frequencies_hz[:count]


def table(title, base_name, base, rows):
    print(f"\n### {title}\n")
    print("| model | " + " | ".join(f"f{i + 1}" for i in range(len(base))) + " |")
    print("|---|" + "---|" * len(base))
    print(f"| {base_name} (Hz) | " + " | ".join(f"{v:.3f}" for v in base) + " |")
    for name, f in rows:
        print(f"| {name} | " + " | ".join(f"{v:.3f} ({v / b - 1:+.2%})" for v, b in zip(f, base)) + " |", flush=True)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="coarser meshes")
    args = p.parse_args(argv)
    from ancf_taichi.config import MaterialConfig
    from ancf_taichi.io import calculix as cx
    from ancf_taichi.materials.laminate import Laminate, PlySpec
    from ancf_taichi.materials.ply import Ply
    from ancf_taichi.runtime import init_taichi

    init_taichi("cpu", "f64")
    t0 = time.perf_counter()
    have_ccx = cx.find_ccx() is not None
    ancf_meshes, ccx_meshes = ((4, 8), (8, 16)) if args.quick else ((4, 8, 16), (8, 16, 32))

    h, E, nu, rho = 0.004, 70e9, 0.3, 2700.0
    donnell = ref.donnell_panel(L, R, ANGLE, h, E, nu, rho, 6)
    iso = Laminate.isotropic(E, nu, rho, h)
    rows = [(f"ANCF {n} x {n}", ancf_frequencies(n, MaterialConfig(E=E, nu=nu, rho=rho, thickness=h)))
            for n in ancf_meshes]
    if have_ccx:
        rows += [(f"CalculiX S8R {n} x {n}", ccx_frequencies(n, iso)) for n in ccx_meshes]
        rows += [(f"CalculiX S8R {n} x {n}, G13 = G23 x 100", ccx_frequencies(n, iso, "rigid"))
                 for n in ccx_meshes]
    table(f"Isotropic panel, h = {h * 1e3:g} mm: against Donnell-Mushtari, half-waves (m, n) "
          + ", ".join(f"({m}, {n})" for _, m, n in donnell), "Donnell", np.array([f for f, _, _ in donnell]), rows)

    # IEA-15-240-RWT.yaml (windio's copy): materials "Gelcoat" and "glass_triax"
    gel = Ply.isotropic(3.44e9, 0.3, 1235.0, name="Gelcoat")
    tri = Ply(name="glass_triax", E1=28.7e9, E2=16.6e9, G12=8.4e9, nu12=0.5, rho=1940.0, E3=16.7e9, G13=3.49e9,
              G23=3.49e9, nu13=0.0, nu23=0.17)
    skin = Laminate(plies=(PlySpec(gel, 0.001, 0.0), PlySpec(tri, 0.0013, 0.0), PlySpec(tri, 0.0013, 0.0)),
                    reference="outer", ref_dir=(1.0, 0.0, 0.0))
    rows = [(f"ANCF {n} x {n}", ancf_frequencies(n, laminate=skin)) for n in ancf_meshes]
    if have_ccx:
        base = ccx_frequencies(ccx_meshes[-1], skin)
        rows += [(f"CalculiX S8R {n} x {n}", ccx_frequencies(n, skin)) for n in ccx_meshes[:-1]]
        rows += [(f"CalculiX S8R {n} x {n}, G13 = G23 x 100", ccx_frequencies(n, skin, "rigid")) for n in ccx_meshes]
        table("Blade skin laminate (gelcoat 1 mm + triax 2 x 1.3 mm, outer surface meshed): against CalculiX "
              f"S8R {ccx_meshes[-1]} x {ccx_meshes[-1]}", f"CalculiX {ccx_meshes[-1]} x {ccx_meshes[-1]}", base, rows)
        uni = Ply(name="glass_uni", E1=44.6e9, E2=17.0e9, G12=3.27e9, nu12=0.262, rho=1940.0, E3=16.7e9,
                  G13=3.48e9, G23=3.5e9, nu13=0.35, nu23=0.264)
        cap = Laminate(plies=(PlySpec(gel, 0.001, 0.0), PlySpec(tri, 0.0013, 0.0), PlySpec(uni, 0.03, 0.0),
                              PlySpec(tri, 0.0013, 0.0)), reference="outer", ref_dir=(1.0, 0.0, 0.0))

        def layup(n):
            return [skin if j < n // 2 else cap for i in range(n) for j in range(n)]

        n_top = ccx_meshes[-1]
        base = ccx_frequencies(n_top, layup(n_top))
        rows = [(f"ANCF {n} x {n}", ancf_frequencies(n, laminate=layup(n)))
                for n in ancf_meshes + (2 * ancf_meshes[-1],)]
        rows += [(f"CalculiX S8R {n} x {n}", ccx_frequencies(n, layup(n))) for n in ccx_meshes[:-1]]
        rows += [(f"CalculiX S8R {n} x {n}, G13 = G23 x 100", ccx_frequencies(n, layup(n), "rigid"))
                 for n in ccx_meshes]
        table("Laminate jump (half the arc the skin above, half a 34 mm glass-UD laminate; outer surface meshed): "
              f"against CalculiX S8R {n_top} x {n_top}", f"CalculiX {n_top} x {n_top}", base, rows)
    else:
        print("\n(ccx not found: the laminate table needs CalculiX)")
        for name, f in rows:
            print(name, np.round(f, 3))
    print(f"\n(total {time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
