"""``ancf-blade run``: the transient analysis M q'' = Q_k(q) + Q_e(q, t) (paper Secs 5, 6), the main job.

The integrator (HHT-alpha or central difference) reports the state at the output times to a
:class:`Recorder`, which keeps the histories and, at every integrator checkpoint, rewrites atomically:

* ``checkpoint.npz``  - the integrator state *and* the outputs recorded up to it, so ``--resume``
  continues from there and gives the same answer as an uninterrupted run;
* ``tip_history.csv`` - time and the displacement of each named point;
* ``states.npz``      - the nodal coordinates at the output times;
* ``summary.json``    - with ``status`` "running" until the run ends ("ok", "interrupted", "failed");
* ``vtk/*.vtu`` and ``vtk/series.pvd`` - the deformed surface (at most ``MAX_VTK_FRAMES`` frames).

A run stopped by Ctrl-C writes everything it computed; one killed outright leaves the files of its last
checkpoint, each complete (atomic writes).
"""
from __future__ import annotations

import logging
import math
import time

import numpy as np

from ..errors import InputError, OutputError, SolverError
from ..io.case_toml import case_to_toml
from ..io.results import interrupts_deferred, read_npz, write_csv, write_json, write_npz
from ..solvers.integration import CHECKPOINT_SECONDS
from .common import build_model, model_summary, output_dir

log = logging.getLogger(__name__)

MAX_VTK_FRAMES = 50
REC_PREFIX = "rec__"


def make_integrator(solver_cfg):
    if solver_cfg.integrator == "explicit":
        from ..solvers.explicit import CentralDifference

        return CentralDifference.from_config(solver_cfg)
    from ..solvers.hht import HHTAlpha

    return HHTAlpha.from_config(solver_cfg)


class Recorder:
    """Observer of the integrator: records outputs, writes result files atomically."""

    def __init__(self, model, case, out, times, rotor_system=None):
        self.model, self.case, self.out, self.times = model, case, out, times
        self.rotor_system = rotor_system  # PrescribedRotation: tip displacements in the hub's frame
        self.names = sorted(model.mesh.points)
        self.q_ref = model.expand(model.q0)
        self.t: list = []
        self.u: list = []       # (n_points, 3) per output
        self.q: list = []       # full coordinates per output
        self.e: list = []       # rotor runs: the whole blade's energy terms per output (rotor.ENERGY_TERMS)
        self.vtk_stride = max(1, math.ceil(len(times) / MAX_VTK_FRAMES))
        self.vtk_entries: list = []
        self.state = None
        self.n_state = 0        # outputs recorded when self.state was taken (they go with it)
        self.t_saved = None     # time of the state that checkpoint.npz holds on disk (None: none written)
        self.started = time.perf_counter()
        self.skin = getattr(model, "skin", None)  # laminated skins: ply results at every output
        self.envelope = None
        self.ply_last = None
        if self.skin is not None:
            from ..materials.skin import Envelope

            self.envelope = Envelope(self.skin)

    # -- integrator callbacks -------------------------------------------------------------------
    def observe(self, t, q, v, a):
        if self.rotor_system is None:
            q_full = self.model.expand(q)
            q_seen = q_full
        else:  # inertial coordinates in states and VTK; displacements seen from the hub
            q_full = self.rotor_system.full(q, t)
            q_seen = self.rotor_system.to_rotating(q_full, t)
            from ..rotor import ENERGY_TERMS

            terms = self.rotor_system.energies(t, q, v, a)
            self.e.append([terms[k] for k in ENERGY_TERMS])
        self.t.append(float(t))
        self.u.append(np.array([self.model.displacement(n, q_seen) for n in self.names]))
        self.q.append(q_full)
        k = len(self.t) - 1
        cells = None
        if self.skin is not None:
            res = self.skin.results(q_full)
            self.envelope.update(float(t), res)
            self.ply_last = (float(t), res)
            cells = self.skin.cell_data(res)
        if self.case.output.vtk and (k % self.vtk_stride == 0 or k == len(self.times) - 1):
            from ..io.vtk import write_surface_vtu

            name = f"frame_{k:05d}.vtu"
            write_surface_vtu(self.out / "vtk" / name, self.model.mesh, q_full,
                              subdivisions=self.case.output.vtk_subdivisions,
                              point_data={"displacement": q_full - self.q_ref}, cell_data=cells)
            self.vtk_entries = [e for e in self.vtk_entries if e[1] != name] + [(float(t), name)]

    def checkpoint(self, state):
        self.state = dict(state)
        self.n_state = len(self.t)
        with interrupts_deferred():  # a Ctrl-C waits for the checkpoint's files, then stops the run
            self.flush(status="running")

    # -- files ----------------------------------------------------------------------------------
    def records(self, n: int | None = None) -> dict:
        """The first ``n`` outputs (all by default) as arrays."""
        n = len(self.t) if n is None else n
        rec = {REC_PREFIX + "t": np.array(self.t[:n]),
               REC_PREFIX + "u": np.array(self.u[:n]).reshape(n, len(self.names), 3),
               REC_PREFIX + "q": np.array(self.q[:n]).reshape(n, self.model.n_dofs)}
        if self.rotor_system is not None:
            rec[REC_PREFIX + "e"] = np.array(self.e[:n]).reshape(n, -1)
        return rec

    def trim(self) -> None:
        """Drop an output that an interrupt inside ``observe`` left half-recorded."""
        n = min(len(self.t), len(self.u), len(self.q))
        if self.rotor_system is not None:
            n = min(n, len(self.e))
            del self.e[n:]
        del self.t[n:], self.u[n:], self.q[n:]

    def restore(self, data: dict) -> dict:
        """Split a checkpoint file into the integrator state and this recorder's records."""
        state = {k: v for k, v in data.items() if not k.startswith(REC_PREFIX) and k != "case_toml"}
        n = len(data[REC_PREFIX + "t"])
        if "next_output" in state and int(state["n_outputs"]) == len(self.times):
            n = min(n, int(state["next_output"]))  # the outputs the integrator had emitted at the state
        self.t = list(data[REC_PREFIX + "t"][:n])
        self.u = list(data[REC_PREFIX + "u"][:n])
        self.q = list(data[REC_PREFIX + "q"][:n])
        if self.rotor_system is not None:
            self.e = [list(r) for r in data[REC_PREFIX + "e"][:n]]
        self.n_state = n
        self.vtk_entries = [(float(self.t[k]), f"frame_{k:05d}.vtu") for k in range(n)
                            if k % self.vtk_stride == 0 or k == len(self.times) - 1]
        self.state = state
        self.t_saved = float(state["t"])
        return state

    def flush(self, status: str, stats: dict | None = None, message: str = "") -> dict:
        out = self.out
        self.trim()
        if self.state is not None:
            # the state with the outputs recorded up to it, not those recorded after it (a run stopped
            # between checkpoints would otherwise repeat them when resumed)
            write_npz(out / "checkpoint.npz", case_toml=np.array(case_to_toml(self.case)),
                      **self.state, **self.records(self.n_state))
            self.t_saved = float(self.state["t"])
        header = ["t"] + [f"{n}_u{c}" for n in self.names for c in "xyz"]
        rows = [[t] + u.reshape(-1).tolist() for t, u in zip(self.t, self.u)]
        write_csv(out / "tip_history.csv", header, rows)
        write_npz(out / "states.npz", t=np.array(self.t),
                  q=np.array(self.q).reshape(len(self.q), self.model.n_dofs), points=np.array(self.names))
        if self.case.output.vtk and self.vtk_entries:
            from ..io.vtk import write_pvd

            write_pvd(out / "vtk" / "series.pvd", self.vtk_entries)
        summary = self.summary(status, stats, message)
        if self.skin is not None and self.ply_last is not None:
            t_last, res = self.ply_last
            env = self.envelope.as_results()
            write_npz(out / "ply_results.npz", t=np.array(t_last), **self.skin.padded_gauss(res),
                      **{k: res[k] for k in res if k not in ("gauss", "worst")},
                      **{"envelope_" + k: env[k] for k in env if k != "worst"},
                      layup=np.asarray(self.skin.data["layup"]))
            summary["composite"] = {**self.skin.summary(res), "t": t_last, "worst_over_time": env["worst"]}
        write_json(out / "summary.json", summary)
        return summary

    def summary(self, status, stats, message) -> dict:
        model = self.model
        last = {n: self.u[-1][i].tolist() for i, n in enumerate(self.names)} if self.u else {}
        peaks = {}
        if self.u:
            U = np.array(self.u)  # (n_t, n_points, 3)
            for i, n in enumerate(self.names):
                k = int(np.argmax(np.abs(U[:, i, 2])))
                peaks[n] = {"t": self.t[k], "u_z": float(U[k, i, 2])}
        stats = dict(stats or {})
        energies = {k: stats.pop(k) for k in ("kinetic_energy", "strain_energy", "external_work",
                                              "damping_dissipation", "numerical_dissipation",
                                              "initial_energy") if k in stats}
        if self.rotor_system is not None:
            # the integrator's balance is that of the free coordinates, whose strain energy changes with
            # the prescribed root too: the whole blade's balance replaces it (rotor.energy_balance)
            from ..rotor import energy_balance

            energies = energy_balance(self.t, self.e)
        return {
            "analysis": "transient",
            "case": self.case.name,
            "status": status,
            "message": message,
            "model": model_summary(model),
            "mass": float(model.total_mass),
            "t_reached": self.t[-1] if self.t else 0.0,
            "t_end": self.case.solver.t_end,
            "n_outputs": len(self.t),
            "tip_displacements": last,
            "peak_transverse": peaks,
            "energies": energies,
            "solver_stats": stats,
            "model_stats": dict(model.stats),
            "output_dir": str(self.out),
        }


class _Progress:
    """tqdm bar over simulated time (seconds), with the step size and the expected finish."""

    def __init__(self, t0, t_end, enabled):
        self.bar = None
        if enabled:
            from tqdm import tqdm

            self.bar = tqdm(total=t_end, initial=t0, unit="s", dynamic_ncols=True,
                            bar_format="{l_bar}{bar}| t = {n:.4f}/{total:.4g} s [{elapsed}<{remaining}]{postfix}")
        self.last = 0.0

    def __call__(self, t, h):
        if self.bar is None:
            return
        now = time.perf_counter()
        if now - self.last > 0.2:
            self.bar.n = min(float(t), self.bar.total)
            self.bar.set_postfix_str(f"h = {h:.3e} s", refresh=False)
            self.bar.refresh()
            self.last = now

    def close(self, t=None):
        if self.bar is not None:
            if t is not None:
                self.bar.n = min(float(t), self.bar.total)
                self.bar.refresh()
            self.bar.close()


def case_differences(stored_toml: str, case, *, assumed: dict | None = None, ignore=()) -> list:
    """The case keys ("section.key") in which the checkpoint's case (``stored_toml``) differs from
    ``case``, leaving out those in ``ignore``. A key the stored case lacks (a checkpoint written before
    the key existed) takes its value from ``assumed`` ({section: {key: value}}: what the older code did
    without it) if given there, and otherwise counts only if ``case`` does not hold it at its default:
    a new key's default keeps the behaviour of the code that had none."""
    import dataclasses
    import tomllib

    def flat(d, pre=""):
        out = {}
        for k, v in d.items():
            out.update(flat(v, f"{pre}{k}.") if isinstance(v, dict) else {f"{pre}{k}": v})
        return out

    try:
        old = flat(tomllib.loads(stored_toml))
    except tomllib.TOMLDecodeError:
        return ["(the checkpoint's case does not parse)"]
    for section, keys in (assumed or {}).items():
        for name, value in keys.items():
            old.setdefault(f"{section}.{name}", value)
    new = flat(tomllib.loads(case_to_toml(case)))
    differ, added = [], []
    for key in sorted(set(old) | set(new)):
        if key in ignore or (key in old and key in new and old[key] == new[key]):
            continue
        section, _, name = key.partition(".")
        obj = getattr(case, section, None)
        fields = {f.name: f for f in dataclasses.fields(obj)} if dataclasses.is_dataclass(obj) else {}
        f = fields.get(name)
        if key not in old and f is not None and f.default is not dataclasses.MISSING and new[key] == f.default:
            added.append(key)
            continue
        differ.append(key)
    if added and not differ:
        log.info("--resume: the checkpoint predates %s; resumed with their defaults", ", ".join(added))
    return differ


def _read_checkpoint(case) -> dict:
    """The checkpoint of ``case``'s output folder for ``--resume``: an InputError (nothing created) when
    there is none, it cannot be read, or it belongs to another case."""
    from pathlib import Path

    out = Path(case.output.dir)
    ck = out / "checkpoint.npz"
    if not ck.is_file():
        raise InputError(f"--resume: no checkpoint in {str(out)!r}; run without --resume first")
    data = read_npz(ck)
    stored = str(data.get("case_toml"))
    if stored != case_to_toml(case):
        differ = case_differences(stored, case)
        if differ:
            raise InputError(f"--resume: the checkpoint in {str(out)!r} belongs to another case (its case file "
                             f"or overrides differ in {', '.join(differ[:6])}{', ...' if len(differ) > 6 else ''})")
    missing = [k for k in ("t", REC_PREFIX + "t", REC_PREFIX + "u", REC_PREFIX + "q") if k not in data]
    if missing:
        raise OutputError(f"--resume: the checkpoint {str(ck)!r} is incomplete or from another version of "
                          f"ancf_taichi (it lacks {', '.join(missing)}); run without --resume")
    return data


def run_transient(case, *, resume: bool = False, progress: bool = True, model=None) -> dict:
    from ..solvers.hht import output_grid

    t_start = time.perf_counter()
    timings = {}
    s = case.solver
    times = output_grid(0.0, s.t_end, s.dt_output)
    integrator = make_integrator(s)  # validates the solver parameters before anything is built
    if getattr(case, "rotor", None) is not None:
        from ..rotor import check_rotor_case

        check_rotor_case(case)
    if getattr(case, "rotor", None) is not None and any(s.rayleigh):
        raise InputError(f"solver.rayleigh = {list(s.rayleigh)} with a [rotor] transient: Rayleigh damping "
                         "acts on the absolute velocities and would brake the rotation itself; use "
                         "rayleigh = [0, 0] (HHT alpha < 0 damps the unresolved modes)")
    data = _read_checkpoint(case) if resume else None  # before any model or folder is made
    if model is None:
        model, timings = build_model(case)
    out = output_dir(case)
    system, v0 = model, np.zeros(model.n)
    if getattr(case, "rotor", None) is not None:  # the root follows the hub (rotor.py)
        from ..rotor import PrescribedRotation, Rotor

        system = PrescribedRotation(model, Rotor(case.rotor))
        v0 = system.v0
    rec = Recorder(model, case, out, times, rotor_system=None if system is model else system)
    state = None
    if resume:
        try:
            state = rec.restore(data)
            t_resume = float(state["t"])
        except (KeyError, ValueError, IndexError, TypeError) as exc:
            raise OutputError(f"--resume: the checkpoint {str(out / 'checkpoint.npz')!r} is incomplete or "
                              f"from another version of ancf_taichi ({type(exc).__name__}: {exc}); run "
                              "without --resume") from None
        log.info("resuming at t = %.6g s", t_resume)
    bar = _Progress(float(state["t"]) if state else 0.0, s.t_end, progress)
    status, message, stats = "ok", "", {}
    plotter = None
    if case.output.plots:  # matplotlib imported by a second process (prestarted by the CLI)
        from ..viz.plot_worker import PlotWorker

        plotter = PlotWorker.start()
    t1 = time.perf_counter()
    try:
        stats = integrator.integrate(system, model.q0, v0, s.t_end, times, rec.observe,
                                     state=state, checkpoint=rec.checkpoint, progress=bar)
    except KeyboardInterrupt:
        status, message = "interrupted", "interrupted by the user: results so far are written; " + (
            f"--resume continues from the last checkpoint (t = {rec.t_saved:.6g} s)" if rec.t_saved is not None
            else f"no checkpoint was due yet (every {CHECKPOINT_SECONDS:g} s of wall time, or "
                 "solver.checkpoint_every steps), so --resume has none to continue from")
    except SolverError as exc:
        status, message = "failed", str(exc)
    except OutputError as exc:  # disk full, folder gone read-only: every file there is still complete
        kept = (f"; each file in {str(out)!r} is complete (atomic writes), checkpoint.npz holds t = "
                f"{rec.t_saved:.6g} s and --resume continues from it once the file system takes writes again"
                if rec.t_saved is not None else "")
        if plotter is not None:
            plotter.close()
        raise OutputError(f"{exc}{kept}") from None
    finally:
        rec.trim()
        bar.close(rec.t[-1] if rec.t else None)
    timings["integrate_s"] = time.perf_counter() - t1
    if plotter is not None and len(rec.t) > 1:
        from ..viz.plot_worker import tip_history_arrays

        U = np.array(rec.u)
        plotter.submit("plot_tip_history", tip_history_arrays(rec.t, {n: U[:, i] for i, n in enumerate(rec.names)}),
                       out / "tip_deflection.png", title=f"{case.name}: transverse deflection of the tip points")
    elif plotter is not None:
        plotter.close()
        plotter = None
    stats = dict(stats)
    timings["total_s"] = time.perf_counter() - t_start
    stats["timings"] = timings
    try:
        summary = rec.flush(status, stats, message)  # while the worker draws
    except BaseException:
        if plotter is not None:
            plotter.close()
        raise
    if plotter is not None:
        plotter.result()
    if status == "failed":
        raise SolverError(message + f" (results up to t = {summary['t_reached']:.6g} s written in {out})")
    return summary
