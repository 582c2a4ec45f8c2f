"""Explicit central-difference integration (velocity-Verlet form) of ``M a = Q_k + Q_e - C v``.

Each step::

    v_half  = v_n + h/2 a_n
    q_{n+1} = q_n + h v_half
    (M + h/2 C) a_{n+1} = Q_k(q_{n+1}) + Q_e(q_{n+1}, t_{n+1}) - C v_half
    v_{n+1} = v_half + h/2 a_{n+1}

i.e. ``M a_{n+1} = Q(q_{n+1}, t_{n+1}) - C v_{n+1}``: the classical central-difference method with the
centred velocity in the damping term (second order, damping implicit). The constant matrix M (or
``M + h/2 C`` with Rayleigh damping) is factorised once by Cholesky; no tangent is needed.

Stable step: ``h = safety * 2 / omega_max`` with ``omega_max^2`` the largest eigenvalue of
``M^-1 K(q0)`` (Lanczos, ``eigsh(K, M, which="LA")``; dense for small n; power iterations as a
fallback). With the damping implicit the limit ``omega h <= 2`` does not depend on the damping ratio.
The estimate holds for the reference state: a tangent that stiffens under large deformation lowers
the true limit, hence the safety factor; a blow-up raises :class:`SolverError`. The same integrate /
observer / checkpoint / state contract as :class:`~ancf_taichi.solvers.hht.HHTAlpha`.
"""
from __future__ import annotations

import logging
import time as _time
from typing import Callable

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import InputError, SolverError, check_int, check_positive, check_range
from .integration import (
    STATE_VERSION, CheckpointClock, Energy, check_initial, emit_outputs, prepare_run, strain_energy_at,
)
from .linalg import SPDFactor

log = logging.getLogger(__name__)

_COUNTERS = ("steps", "force_evaluations", "tangent_evaluations", "outputs")


def max_frequency(K, M, Mf=None, *, dense_below: int = 200, tol: float = 1e-6, seed: int = 0) -> float:
    """omega_max = sqrt(largest eigenvalue of ``K phi = lam M phi``) in rad/s."""
    n = K.shape[0]
    if n <= dense_below:
        Kd = K.toarray() if sp.issparse(K) else np.asarray(K, dtype=float)
        Md = M.toarray() if sp.issparse(M) else np.asarray(M, dtype=float)
        lam = float(sla.eigh(Kd, Md, eigvals_only=True, subset_by_index=[n - 1, n - 1])[0])
        return float(np.sqrt(max(lam, 0.0)))
    K = sp.csr_matrix(K, dtype=float)
    M = sp.csr_matrix(M, dtype=float)
    if Mf is None:
        Mf = SPDFactor(M)
    Minv = spla.LinearOperator((n, n), matvec=Mf.solve, dtype=float)
    v0 = np.random.default_rng(seed).standard_normal(n)
    try:
        lam = spla.eigsh(K, k=1, M=M, Minv=Minv, which="LA", tol=tol, v0=v0, return_eigenvectors=False)
        return float(np.sqrt(max(float(lam[0]), 0.0)))
    except spla.ArpackNoConvergence:
        log.warning("Lanczos did not converge for omega_max; using 200 power iterations")
    x = v0
    lam = 0.0
    for _ in range(200):
        y = Mf.solve(K @ x)
        x = y / np.linalg.norm(y)
        lam = float(x @ (K @ x)) / float(x @ (M @ x))
    return float(np.sqrt(max(lam, 0.0)))


class CentralDifference:
    """Explicit central differences with the stable step of the reference state.

    Parameters
    ----------
    h : step (s); ``None``: ``safety`` times the stable step of K(q0). A given h above the stable step
        is used as given, with a warning.
    safety : fraction of the stable step (default 0.8).
    h_max : upper bound on the automatic step (s), e.g. ``solver.h_max``.
    rayleigh : (a_R, b_R) of ``C = a_R M + b_R K(q0)``.
    checkpoint_every : call ``checkpoint`` every this many steps (and at the end); None (the default):
        by wall time (:class:`~ancf_taichi.solvers.integration.CheckpointClock`).
    """

    name = "central_difference"

    def __init__(self, h: float | None = None, *, safety: float = 0.8, h_max: float | None = None,
                 rayleigh=(0.0, 0.0), checkpoint_every: int | None = None):
        self.h = None if h is None else check_positive("h", h)
        self.safety = check_range("safety", safety, 0.0, 1.0, lo_open=True)
        self.h_max = None if h_max is None else check_positive("solver.h_max", h_max)
        if not isinstance(rayleigh, (list, tuple)) or len(rayleigh) != 2:
            raise InputError(f"solver.rayleigh = {rayleigh!r} must be a list of 2 numbers")
        self.rayleigh = tuple(check_range(f"solver.rayleigh[{i}]", r, 0.0, None) for i, r in enumerate(rayleigh))
        self.checkpoint_every = None if checkpoint_every is None else check_int("checkpoint_every",
                                                                                checkpoint_every, 1)

    @classmethod
    def from_config(cls, cfg, **overrides) -> "CentralDifference":
        """From a SolverConfig: ``h_max``, ``rayleigh`` and ``checkpoint_every`` (when set);
        ``fixed_step = true`` takes ``h_initial`` as h.

        (``solver.safety`` is the HHT step controller's factor; the stable-step fraction stays 0.8
        unless given here.)
        """
        kw = dict(h_max=cfg.h_max, rayleigh=tuple(cfg.rayleigh))
        if cfg.fixed_step:
            kw["h"] = cfg.h_initial
        if getattr(cfg, "checkpoint_every", None) is not None:
            kw["checkpoint_every"] = cfg.checkpoint_every
        kw.update(overrides)
        return cls(**kw)

    def stable_step(self, system, M=None, Mf=None) -> tuple[float, float]:
        """(h_stable, omega_max) of the reference state: ``2 / omega_max``, without the safety factor."""
        M = sp.csr_matrix(system.mass() if M is None else M, dtype=float)
        K = system.stiffness(np.asarray(system.q0, dtype=float))
        w = max_frequency(K, M, Mf)
        if w == 0.0:
            return np.inf, 0.0
        return 2.0 / w, w

    def integrate(
        self,
        system,
        q0,
        v0,
        t_end: float,
        output_times=None,
        observer: Callable | None = None,
        *,
        t0: float = 0.0,
        state: dict | None = None,
        checkpoint: Callable | None = None,
        progress: Callable | None = None,
    ) -> dict:
        """Same contract as :meth:`HHTAlpha.integrate`."""
        wall0 = _time.perf_counter()
        t0, t_end, times, M, Mf, C = prepare_run(system, self.name, state, t0, t_end, output_times, self.rayleigh)
        count = dict.fromkeys(_COUNTERS, 0)
        clock = CheckpointClock(self.checkpoint_every)

        set_time = getattr(system, "set_time", None)  # optional: time-dependent constraints

        def forces(q, v, t):
            if set_time is not None:
                set_time(t)
            qk = np.asarray(system.elastic_force(q), dtype=float)
            qe = np.asarray(system.external_force(q, t), dtype=float)
            count["force_evaluations"] += 1
            Q = qk + qe
            if C is not None:
                Q = Q - C @ v
            return Q, qe

        def dpow(v):
            return 0.0 if C is None else float(v @ (C @ v))

        factors = {}

        def accel_factor(dt):
            """Factor of M + dt/2 C (M's own when undamped); at most two step sizes occur."""
            if C is None:
                return Mf
            if dt not in factors:
                if len(factors) > 2:
                    factors.clear()
                factors[dt] = SPDFactor(sp.csr_matrix(M + (0.5 * dt) * C))
            return factors[dt]

        if state is None:
            q, v = check_initial(system, q0, v0)
            if set_time is not None:
                set_time(t0)
            h_stable, w_max = self.stable_step(system, M, Mf)
            count["tangent_evaluations"] += 1
            if self.h is None:
                h = self.safety * h_stable
                if self.h_max is not None:
                    h = min(h, self.h_max)
                if not np.isfinite(h):
                    raise InputError("the system has no stiffness: give the step h explicitly")
            else:
                h = self.h
                if h > h_stable:
                    log.warning("h = %.3g s is above the stable step %.3g s (omega_max = %.4g rad/s)",
                                h, h_stable, w_max)
            t = t0
            Q, Qe = forces(q, v, t)
            a = Mf.solve(Q)
            energy = Energy(0.5 * float(v @ (M @ v)), float(system.strain_energy(q)))
            next_out = emit_outputs(times, 0, t0, t0, q, v, a, q, v, a, observer)
            count["outputs"] += next_out
        else:
            t = float(state["t"])
            q = np.array(state["q"], dtype=float)
            v = np.array(state["v"], dtype=float)
            a = np.array(state["a"], dtype=float)
            Qe = np.array(state["Qe"], dtype=float)
            h, h_stable, w_max = float(state["h"]), float(state["h_stable"]), float(state["omega_max"])
            for k in _COUNTERS:
                count[k] = int(state[f"count_{k}"])
            energy = Energy.from_state(state)
            if int(state["n_outputs"]) == times.size:
                next_out = int(state["next_output"])
            else:
                next_out = int(np.searchsorted(times, t, side="right"))

        def as_state():
            st = dict(
                integrator=self.name, version=STATE_VERSION, t0=t0, t=t, q=q.copy(), v=v.copy(), a=a.copy(),
                Qe=Qe.copy(), h=h, h_stable=h_stable, omega_max=w_max, next_output=next_out,
                n_outputs=times.size,
            )
            st.update({f"count_{k}": c for k, c in count.items()})
            st.update(energy.as_state())
            return st

        while t < t_end:
            k = count["steps"] + 1
            t1 = min(t0 + k * h, t_end)
            if t_end - t1 < 1e-12 * max(h, abs(t_end)):
                t1 = t_end
            dt = t1 - t
            v_half = v + (0.5 * dt) * a
            q1 = q + dt * v_half
            Q1, Qe1 = forces(q1, v_half, t1)  # Q_k + Q_e - C v_half
            a1 = accel_factor(dt).solve(Q1)
            v1 = v_half + (0.5 * dt) * a1
            if not (np.all(np.isfinite(q1)) and np.all(np.isfinite(a1))):
                msg = (
                    f"central difference became unstable at t = {t1:.9g} s with h = {h:.3g} s "
                    f"(stable step of K(q0): {h_stable:.3g} s, omega_max = {w_max:.4g} rad/s); "
                    "the tangent may have stiffened: lower the safety factor or use HHT"
                )
                if checkpoint is not None:
                    checkpoint(as_state())
                raise SolverError(msg)
            dW = 0.5 * float((Qe + Qe1) @ (q1 - q))
            dD = 0.5 * dt * (dpow(v) + dpow(v1))
            energy.update(0.5 * float(v1 @ (M @ v1)), strain_energy_at(system, q1, t1), dW, dD)
            before = next_out
            next_out = emit_outputs(times, next_out, t, t1, q, v, a, q1, v1, a1, observer)
            count["outputs"] += next_out - before
            t, q, v, a, Qe = t1, q1, v1, a1, Qe1
            count["steps"] += 1
            if progress is not None:
                progress(t, dt)
            if checkpoint is not None and clock.due(count["steps"], t >= t_end):
                checkpoint(as_state())
        stats = {"integrator": self.name, "t": t}
        stats.update(count)
        stats.update(h=h, h_stable=h_stable, omega_max=w_max)
        stats.update(energy.report())
        stats["wall_time_s"] = _time.perf_counter() - wall0
        log.info(
            "central difference: t = %.6g s in %d steps of h = %.3g s (stable %.3g s), numerical "
            "dissipation %.3g J, %.2f s", t, count["steps"], h, h_stable, stats["numerical_dissipation"],
            stats["wall_time_s"],
        )
        return stats
