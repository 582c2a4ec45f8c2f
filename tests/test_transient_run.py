"""The transient main job (``ancf-blade run``, analyses/transient.py) when it is stopped, killed, resumed
or fed bad input (issue #4, "What must be shown"; docs/time_integration.md, "Verification on the
element model"). The cases are small: a cantilever strip of 2 plate elements (36 free coordinates)
under gravity, and the Example 1 blade for 20 ms with central differences.

The subprocess tests run the real CLI (``python -m ancf_taichi.cli run CASE --out DIR -q``), wait for
its first checkpoint and then SIGKILL or SIGINT it.
"""
from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from ancf_taichi.analyses import transient as tr
from ancf_taichi.cli import load_case, main
from ancf_taichi.config import (GeometryConfig, LoadsConfig, MaterialConfig, OutputConfig, SolverConfig,
                                default_case)
from ancf_taichi.errors import SolverError
from ancf_taichi.io.case_toml import case_to_toml
from ancf_taichi.io.results import read_json, read_npz

pytestmark = pytest.mark.usefixtures("taichi_runtime")

REPO = Path(__file__).resolve().parents[1]
RESULT_FILES = ("summary.json", "tip_history.csv", "states.npz", "checkpoint.npz")


def strip_case(out, name="strip", **solver):
    """Cantilever strip 1 m x 0.1 m x 10 mm, 2 elements, gravity applied suddenly; HHT at 1e-6."""
    kw = dict(t_end=0.3, dt_output=0.01, rtol=1e-6, atol=1e-6, checkpoint_every=50)
    kw.update(solver)
    return default_case().replace(
        name=name,
        geometry=GeometryConfig(kind="plate", length=1.0, width=0.1, nx=2, ny=1),
        material=MaterialConfig(E=1.0e9, nu=0.3, rho=1200.0, thickness=0.01),
        loads=LoadsConfig(gravity=(0.0, 0.0, -9.81)),
        solver=SolverConfig(**kw),
        output=OutputConfig(dir=str(out), vtk=False, plots=False),
    )


def blade_case(out, **solver):
    """Example 1 (the default case) for 20 ms with central differences (264 steps of 76 us)."""
    kw = dict(integrator="explicit", t_end=0.02, dt_output=0.001, checkpoint_every=37)
    kw.update(solver)
    return default_case().replace(solver=SolverConfig(**kw),
                                  output=OutputConfig(dir=str(out), vtk=False, plots=False))


@pytest.fixture(scope="module")
def strip_model(tmp_path_factory):
    """One strip model for the in-process runs (a model holds no state of a run)."""
    from ancf_taichi.analyses.common import build_model

    return build_model(strip_case(tmp_path_factory.mktemp("model")))[0]


def read_history(out: Path):
    with open(out / "tip_history.csv") as fh:
        rows = list(csv.reader(fh))
    return rows[0], np.array(rows[1:], dtype=float)


def check_readable(out: Path) -> dict:
    """Every result file loads and is self-consistent; returns them."""
    for name in RESULT_FILES:
        assert (out / name).is_file(), name
    summary = read_json(out / "summary.json")
    header, hist = read_history(out)
    states = read_npz(out / "states.npz")
    ck = read_npz(out / "checkpoint.npz")
    assert header[0] == "t" and hist.shape[1] == len(header) and hist.shape[0] >= 1
    assert states["q"].shape == (states["t"].size, summary["model"]["n_coordinates"])
    # the checkpoint carries the outputs up to its state, and they are those of the history (the
    # history may be one checkpoint older or newer: each file is replaced atomically, one after another)
    assert ck["rec__t"].size == int(ck["next_output"]) >= 1
    assert float(ck["t"]) >= ck["rec__t"][-1]
    n = min(ck["rec__t"].size, hist.shape[0])
    np.testing.assert_allclose(ck["rec__t"][:n], hist[:n, 0], rtol=1e-9, atol=1e-12)
    return dict(summary=summary, history=hist, states=states, checkpoint=ck)


# ---------------------------------------------------------------------------------------------------
# interrupted (KeyboardInterrupt in the observer) then resumed = uninterrupted, bit for bit
# ---------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("which", ["hht_strip", "explicit_blade"])
def test_interrupted_then_resumed_run_equals_the_uninterrupted_one(tmp_path, monkeypatch, which, strip_model):
    """Ctrl-C (a KeyboardInterrupt raised by Recorder.observe at the k-th output, between two
    checkpoints) then ``resume=True``: tip_history.csv, states.npz, the final tip displacements, the
    solver counters and the energies equal those of an uninterrupted run bit for bit. The outputs
    recorded after the last checkpoint are not written into checkpoint.npz (they used to be, and the
    resumed run then repeated them)."""
    from ancf_taichi.analyses.common import build_model

    if which == "hht_strip":
        make, k_stop, model = strip_case, 17, strip_model
    else:
        make, k_stop = blade_case, 12
        model, _ = build_model(make(tmp_path / "x"))
    full = tr.run_transient(make(tmp_path / "full"), progress=False, model=model)
    assert full["status"] == "ok"

    observe = tr.Recorder.observe
    calls = []

    def interrupting(self, t, q, v, a):
        # from the k_stop-th output on, at the first one with a checkpoint behind it and an output
        # recorded since (so that the interrupt comes between two checkpoints whatever the step sequence)
        calls.append(t)
        if len(calls) >= k_stop and self.state is not None and len(calls) - 1 > self.n_state:
            raise KeyboardInterrupt
        return observe(self, t, q, v, a)

    monkeypatch.setattr(tr.Recorder, "observe", interrupting)
    out = tmp_path / "run"
    stopped = tr.run_transient(make(out), progress=False, model=model)
    monkeypatch.setattr(tr.Recorder, "observe", observe)
    assert stopped["status"] == "interrupted" and "--resume" in stopped["message"]
    assert stopped["n_outputs"] == len(calls) - 1 >= k_stop - 1
    files = check_readable(out)
    assert files["summary"]["status"] == "interrupted"
    ck = files["checkpoint"]
    assert int(ck["next_output"]) < len(calls) - 1  # the interrupt came between two checkpoints

    resumed = tr.run_transient(make(out), resume=True, progress=False, model=model)
    assert resumed["status"] == "ok"
    assert (out / "tip_history.csv").read_bytes() == (tmp_path / "full" / "tip_history.csv").read_bytes()
    a, b = read_npz(out / "states.npz"), read_npz(tmp_path / "full" / "states.npz")
    np.testing.assert_array_equal(a["t"], b["t"])
    np.testing.assert_array_equal(a["q"], b["q"])
    assert resumed["tip_displacements"] == full["tip_displacements"]
    assert resumed["energies"] == full["energies"]
    for key in ("steps", "force_evaluations", "tangent_evaluations", "outputs"):
        assert resumed["solver_stats"][key] == full["solver_stats"][key], key


def test_resume_needs_a_checkpoint_of_the_same_case(tmp_path, capsys, strip_model):
    from ancf_taichi.errors import InputError

    with pytest.raises(InputError, match="no checkpoint"):
        tr.run_transient(strip_case(tmp_path / "a"), resume=True, progress=False, model=strip_model)
    tr.run_transient(strip_case(tmp_path / "b", t_end=0.05), progress=False, model=strip_model)
    case_file = tmp_path / "other.toml"
    case_file.write_text(case_to_toml(strip_case(tmp_path / "b", t_end=0.1)))
    assert main(["run", str(case_file), "--out", str(tmp_path / "b"), "--resume", "-q"]) == 2
    err = capsys.readouterr().err
    assert "belongs to another case" in err and "solver.t_end" in err  # the differing key is named


def test_resume_takes_a_checkpoint_written_before_a_key_existed(tmp_path, strip_model):
    """A checkpoint whose case lacks a key that a later version added (here: geometry.layer_edges and
    solver.refresh_contraction, removed from the stored case) resumes when the case holds that key at
    its default, the behaviour of the code that had no such key; not when it holds another value."""
    import dataclasses

    from ancf_taichi.errors import InputError
    from ancf_taichi.io.results import write_npz

    out = tmp_path / "c"
    case = strip_case(out, t_end=0.05)
    tr.run_transient(case, progress=False, model=strip_model)
    data = read_npz(out / "checkpoint.npz")
    old = "\n".join(ln for ln in str(data["case_toml"]).splitlines()
                    if not ln.startswith(("layer_edges =", "refresh_contraction =")))
    assert old != str(data["case_toml"])
    data["case_toml"] = np.array(old)
    write_npz(out / "checkpoint.npz", **data)
    resumed = tr.run_transient(case, resume=True, progress=False, model=strip_model)
    assert resumed["status"] == "ok"
    other = dataclasses.replace(case, solver=dataclasses.replace(case.solver, refresh_contraction=0.7))
    with pytest.raises(InputError, match="solver.refresh_contraction"):
        tr.run_transient(other, resume=True, progress=False, model=strip_model)


# ---------------------------------------------------------------------------------------------------
# the real CLI in a subprocess: SIGKILL and SIGINT
# ---------------------------------------------------------------------------------------------------
def start_cli(case_file: Path, out: Path) -> subprocess.Popen:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(REPO)] + [p for p in [env.get("PYTHONPATH")] if p])
    env.setdefault("OMP_NUM_THREADS", "2")
    argv = [sys.executable, "-m", "ancf_taichi.cli", "run", str(case_file), "--out", str(out), "-q"]
    # SIGINT as in a terminal: a shell without job control starts background commands (`cmd &`) with
    # SIGINT ignored, the children inherit that and Python then installs no KeyboardInterrupt handler
    return subprocess.Popen(argv, cwd=REPO, env=env, text=True, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def wait_for_checkpoint(proc: subprocess.Popen, out: Path, outputs: int = 3, timeout: float = 180.0):
    """Until checkpoint.npz holds a state with at least ``outputs`` outputs (the run is integrating)."""
    t0 = time.monotonic()
    ck = out / "checkpoint.npz"
    while time.monotonic() - t0 < timeout:
        if proc.poll() is not None:
            raise AssertionError(f"the run ended (status {proc.returncode}) before its checkpoint: "
                                 f"{proc.stderr.read()[-2000:]}")
        if ck.is_file() and (out / "summary.json").is_file() and read_npz(ck)["rec__t"].size >= outputs:
            return
        time.sleep(0.05)
    proc.kill()
    raise AssertionError(f"no checkpoint with {outputs} outputs after {timeout} s")


def kill_and_wait(proc, sig, timeout=60.0):
    proc.send_signal(sig)
    try:
        _, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        raise
    return proc.returncode, err


def test_killed_run_leaves_readable_results_and_resume_finishes_it(tmp_path, strip_model):
    """SIGKILL after the first checkpoints: summary.json ("running"), tip_history.csv, states.npz and
    checkpoint.npz all load and agree with the start of an uninterrupted run; ``--resume`` (here in
    this process) finishes the run with the final tip displacement of the uninterrupted run."""
    out = tmp_path / "killed"
    case_file = tmp_path / "strip.toml"
    case_file.write_text(case_to_toml(strip_case(out, t_end=0.3, checkpoint_every=10)))
    proc = start_cli(case_file, out)
    wait_for_checkpoint(proc, out)
    rc, _ = kill_and_wait(proc, signal.SIGKILL)
    assert rc == -signal.SIGKILL
    files = check_readable(out)
    assert files["summary"]["status"] == "running"
    assert float(files["checkpoint"]["t"]) < 0.3

    ref = tmp_path / "reference"  # checkpoints do not change the run: fewer of them here
    ref_case = load_case(case_file, ["solver.checkpoint_every=1000"], out=ref)
    assert tr.run_transient(ref_case, progress=False, model=strip_model)["status"] == "ok"
    _, h_ref = read_history(ref)
    h_killed = files["history"]
    np.testing.assert_allclose(h_killed, h_ref[: h_killed.shape[0]], rtol=0, atol=1e-12)

    assert main(["run", str(case_file), "--out", str(out), "--resume", "-q"]) == 0
    s_res, s_ref = read_json(out / "summary.json"), read_json(ref / "summary.json")
    assert s_res["status"] == "ok" and s_res["t_reached"] == 0.3
    for name, u in s_ref["tip_displacements"].items():
        np.testing.assert_allclose(s_res["tip_displacements"][name], u, rtol=1e-12, atol=1e-15)
    _, h_res = read_history(out)
    np.testing.assert_allclose(h_res, h_ref, rtol=0, atol=1e-12)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_ctrl_c_exits_130_with_status_interrupted(tmp_path, sig):
    """SIGINT (Ctrl-C) or SIGTERM (a batch scheduler, `timeout`) after the first checkpoints: exit
    status 130, one line on stderr, summary.json status "interrupted" with the results so far, and a
    checkpoint to resume from."""
    out = tmp_path / "sig"
    case_file = tmp_path / "strip.toml"
    case_file.write_text(case_to_toml(strip_case(out, t_end=5.0, checkpoint_every=5)))
    proc = start_cli(case_file, out)
    wait_for_checkpoint(proc, out)
    rc, err = kill_and_wait(proc, sig)
    assert rc == 130, err
    assert err.strip().splitlines() == ["ancf-blade: interrupted; results written so far are kept"], err
    files = check_readable(out)
    s = files["summary"]
    assert s["status"] == "interrupted" and "--resume" in s["message"]
    assert 0.0 < s["t_reached"] < 5.0 and s["n_outputs"] == files["history"].shape[0]
    assert float(files["checkpoint"]["t"]) <= 5.0


def test_a_signal_during_a_checkpoint_write_waits_for_the_files():
    """io.results.interrupts_deferred (around every checkpoint of a transient): SIGINT arriving inside the
    block is held until its end and then raised to its own handler (KeyboardInterrupt), SIGTERM likewise,
    the handlers are restored, and an ignored SIGINT stays ignored. Without it an interrupt inside np.savez
    surfaced as zipfile's ValueError, and the Ctrl-C test above once exited 1 instead of 130. SIGINT's
    handler is set here as the CLI runs it: a suite started in the background of a non-interactive shell
    inherits SIGINT ignored (POSIX), Python then keeps it ignored, and the block rightly holds nothing."""
    from ancf_taichi.io.results import interrupts_deferred

    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    for sig in (signal.SIGINT, signal.SIGTERM):
        reached = []
        old_term = signal.signal(signal.SIGTERM, signal.default_int_handler)  # as the CLI: SIGTERM -> Ctrl-C
        old_int = signal.signal(signal.SIGINT, signal.default_int_handler)
        try:
            with pytest.raises(KeyboardInterrupt):
                with interrupts_deferred():
                    signal.pthread_kill(threading.get_ident(), sig)  # to this thread: delivered now
                    time.sleep(0.05)  # a handler left in place would have raised by now
                    reached.append(sig)
        finally:
            signal.signal(signal.SIGTERM, old_term)
            signal.signal(signal.SIGINT, old_int)
        assert reached == [sig]
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with interrupts_deferred():
            signal.pthread_kill(threading.get_ident(), signal.SIGINT)
            time.sleep(0.05)
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, old)


# ---------------------------------------------------------------------------------------------------
# bad input and solver failures through the case and the CLI
# ---------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("sets, name", [
    (["solver.t_end=0"], "solver.t_end"),
    (["solver.t_end=-1.5"], "solver.t_end"),
    (["solver.dt_output=0"], "solver.dt_output"),
    (["solver.dt_output=-0.01"], "solver.dt_output"),
    (["solver.rtol=0"], "solver.rtol"),
    (["solver.atol=-1e-6"], "solver.atol"),
    (["solver.alpha=0.1"], "solver.alpha"),
    (["solver.alpha=-0.34"], "solver.alpha"),
    (["solver.h_min=0.1", "solver.h_max=0.01"], "solver.h_min"),
    (["solver.checkpoint_every=0"], "solver.checkpoint_every"),
    (["solver.integrator='explicit'", "solver.rtol=-1"], "solver.rtol"),
])
def test_bad_solver_input_is_one_line_with_exit_status_2(tmp_path, capsys, sets, name):
    argv = ["run", "--out", str(tmp_path / "out"), "-q"]
    for s in sets:
        argv += ["--set", s]
    assert main(argv) == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("ancf-blade: error: "), err
    assert name in lines[0] and "Traceback" not in err
    assert not (tmp_path / "out").exists()  # nothing was built or written


def test_bad_case_file_value_from_the_command_line(tmp_path):
    """The same through a case file and a real process: exit status 2, one line, no traceback."""
    case_file = tmp_path / "bad.toml"
    case_file.write_text("[solver]\nalpha = -0.5\nt_end = 1.0\n")
    argv = [sys.executable, "-m", "ancf_taichi.cli", "run", str(case_file), "--out", str(tmp_path / "out"),
            "-q"]
    proc = subprocess.run(argv, cwd=REPO, capture_output=True, text=True, timeout=120,
                          env=dict(os.environ, PYTHONPATH=str(REPO)))
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        "ancf-blade: error: solver.alpha = -0.5 is outside the allowed range [-0.333333, 0]"]
    assert proc.stdout == ""


def test_newton_failure_at_the_smallest_step_says_where_and_keeps_the_results(tmp_path, capsys):
    """A step the Newton iteration cannot take at h_min = h_max = 20 ms (the strip under 1 g; it takes
    three steps first): exit status 3, the message names the time, the step size and the residual;
    summary.json has status "failed" with the same message, tip_history.csv and a checkpoint hold what
    was computed. (The case was 10 g at 50 ms, whose first step was accepted after one unconverged
    iteration while the driver started with the Newton rate eta = uround; started at eta = 1, as
    Radau5, that step fails at t = 0 and leaves no history to check.)"""
    out = tmp_path / "failed"
    case_file = tmp_path / "strip.toml"
    case_file.write_text(case_to_toml(strip_case(out, t_end=1.0)))
    sets = ["solver.h_min=0.02", "solver.h_max=0.02", "solver.h_initial=0.02"]
    argv = ["run", str(case_file), "--out", str(out), "-q"]
    for s in sets:
        argv += ["--set", s]
    assert main(argv) == 3
    err = capsys.readouterr().err
    line = [ln for ln in err.splitlines() if ln.startswith("ancf-blade: solver stopped: ")]
    assert len(line) == 1 and "Traceback" not in err
    msg = line[0]
    for fragment in ("Newton did not converge at t = ", "with step h = 0.02 s", "(h_min = 0.02 s)",
                     "residual |R| = ", "results up to t = "):
        assert fragment in msg, (fragment, msg)
    files = check_readable(out)
    s = files["summary"]
    assert s["status"] == "failed" and s["message"] in msg
    t_fail = float(s["message"].split("at t = ")[1].split(" s")[0])
    assert 0.0 < t_fail < 1.0 and s["t_reached"] <= t_fail
    assert files["history"][-1, 0] == pytest.approx(s["t_reached"]) and files["history"].shape[0] > 1
    assert float(files["checkpoint"]["t"]) == pytest.approx(t_fail)


def test_failure_in_the_model_stops_where_it_happened_and_keeps_the_history(tmp_path, monkeypatch,
                                                                              strip_model):
    """A model whose forces turn non-finite after t = 0.105 s (default h_min = 1e-8 s): the integrator
    cuts the step down to h_min at 0.105 s and stops there with SolverError (time, step, residual); the
    history up to then (outputs to 0.1 s) is written and equals that of an undisturbed run."""
    t_bad = 0.105
    model = strip_model
    ref = tr.run_transient(strip_case(tmp_path / "ref", t_end=0.2), progress=False, model=model)
    case = strip_case(tmp_path / "failed", t_end=0.2)
    good = model.external_force

    def external_force(q, t=0.0):
        f = good(q, t)
        return f * np.nan if t > t_bad else f

    monkeypatch.setattr(model, "external_force", external_force)
    with pytest.raises(SolverError) as exc:
        tr.run_transient(case, progress=False, model=model)
    msg = str(exc.value)
    assert "Newton did not converge at t = " in msg and "non-finite" in msg
    assert "h_min = 1e-08 s" in msg and "residual |R| = " in msg
    t_fail = float(msg.split("at t = ")[1].split(" s")[0])
    assert abs(t_fail - t_bad) < 1e-7
    h = float(msg.split("with step h = ")[1].split(" s")[0])
    assert h <= 1e-8 * (1 + 1e-9)
    summary = read_json(tmp_path / "failed" / "summary.json")
    assert summary["status"] == "failed" and summary["t_reached"] == pytest.approx(0.1)
    assert summary["message"] == msg.split(" (results up to")[0]
    _, hist = read_history(tmp_path / "failed")
    _, hist_ref = read_history(tmp_path / "ref")
    assert hist.shape[0] == 11
    np.testing.assert_array_equal(hist, hist_ref[:11])
    assert ref["status"] == "ok"
