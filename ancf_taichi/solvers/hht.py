"""HHT-alpha time integration of ``M a = Q_k(q) + Q_e(q, t) - C v`` with a constant mass matrix.

The paper (Sec. 6) integrates its equations of motion ``M e'' = Q`` (Sec. 5, Eqs 26-27) with a
sparse HHT integrator at relative and absolute error 1e-6. This module is that integrator for a
system of the :class:`~ancf_taichi.solvers.system.MechanicalSystem` contract; docs/time_integration.md
has the equations.

Scheme (Hilber-Hughes-Taylor, in the form of Negrut et al.), alpha in [-1/3, 0]::

    beta = (1 - alpha)^2 / 4,   gamma = (1 - 2 alpha) / 2
    q1 = q0 + h v0 + h^2/2 ((1 - 2 beta) a0 + 2 beta a1)
    v1 = v0 + h ((1 - gamma) a0 + gamma a1)
    R(a1) = M a1 - (1 + alpha) Q(q1, v1, t1) + alpha Q(q0, v0, t0) = 0,   Q = Q_k + Q_e - C v

solved for a1 by modified Newton with the iteration matrix
``J = M + (1 + alpha) (beta h^2 K + gamma h C)``, K from ``system.stiffness``.

* Modified Newton: J is factorised (:class:`SPDFactor`) and kept while the iterations contract fast;
  the tangent K is re-evaluated when a step needed ``refresh_iterations`` or more iterations or
  contracted slowly (rate > 0.5), or when Newton failed with a stale K (at q_n; where h cannot shrink,
  at the predicted end of the step, q + h v + h^2/2 a at t + h); J is re-factorised with the old
  K when h moved by more than ``refactor_ratio``. A proposed step growth below 20 % is not taken, so
  that J stays valid (Hairer-Wanner's Radau5 policy).
* Newton convergence (Hairer-Wanner): ``eta |dq| <= kappa`` in the weighted RMS norm below, with
  ``dq = beta h^2 da``, the contraction ``theta = |dq_k| / |dq_{k-1}|``, ``eta = theta / (1 - theta)``
  and, for the first iteration, ``eta = max(eta_prev, uround)^0.8`` from the previous step (1 at the
  start, as Radau5's FACCON: no rate is measured yet, so the first step takes two iterations). Where h
  cannot shrink (fixed steps, h_min) the rate is taken over two iterations, no verdict is taken on the
  first ratio, and a failed step is retried once with Newton proper (tangent at every iterate).
* Predictor (the first iterate of a1): a_n; where that leaves the residual above |Q_n| (unresolved
  stiff modes driven (omega h)^2 / 2 times out of balance), the split predictor, the linearised step's
  change of the acceleration in the modes the step does not resolve and a_n in the others, when its
  residual is smaller (:meth:`_HHTRun.predict`; ``predictor = "extrapolated"``: a_n always).
* End-of-step force: ``Q(q1)`` linearised from the last evaluated iterate, ``Q(q1 - dq) - K_J dq - C dv``
  (the last correction is below the Newton tolerance), instead of one more force call per step.
* Local error: the Newmark-family estimate of the displacement error
  ``e = (beta - 1/6) h^2 (a1 - a0)`` (the h^3 q''' term of the truncation error), filtered by
  ``J^-1 M`` (which leaves the resolved modes alone and suppresses the unresolved stiff ones), in the
  weighted RMS norm ``|e| = sqrt(mean((e_i / (atol + rtol max(|q0_i|, |q1_i|)))^2))``. Accepted when
  ``|e| <= 1``; next step ``h * clip(safety |e|^(-1/3), 0.2, 2)`` (no growth right after a rejection), within
  [h_min, h_max]. A step that fails the error test at h_min is accepted with a warning; a Newton
  failure at h_min raises :class:`SolverError`. ``fixed_step``: constant h, no error control.
* Output at the requested times without forcing the step: cubic Hermite interpolation of q from
  (q, v) and of v from (v, a) at the ends of the step that contains the output time; a linear in t.
* Energy balance: ``T + U + D + E_num = T0 + U0 + W``, kinetic T = v.M v / 2, strain energy U, external
  work W (trapezoidal sum of Q_e . dq), damping dissipation D (trapezoidal sum of h v.C v) and the
  numerical dissipation E_num as the remainder.
"""
from __future__ import annotations

import logging
import math
import time as _time
from typing import Callable

import numpy as np
import scipy.sparse as sp

from ..errors import InputError, SolverError, check_int, check_positive, check_range
from .integration import (  # noqa: F401  (re-exported: the integrators' shared bookkeeping)
    CHECKPOINT_SECONDS, STATE_VERSION, _COUNTERS, CheckpointClock, Energy, check_initial, check_state,
    check_times, emit_outputs, hermite, mass_factor, output_grid, pack_matrix, prepare_run, strain_energy_at,
    unpack_matrix,
)
from .linalg import SparseSum, SPDFactor

log = logging.getLogger(__name__)

UROUND = np.finfo(float).eps
#: Newton's step-size limit: a step whose fresh tangent contracted at rate theta limits the next steps to
#: h sqrt(NEWTON_RATE_GOAL / theta) (within [0.5, 2] h), relaxed by NEWTON_LIMIT_RELAX per accepted step
NEWTON_RATE_GOAL = 0.2
NEWTON_LIMIT_RELAX = 1.05
#: h after a Newton failure with a fresh tangent (Radau5 halves h after an unexpected rejection)
NEWTON_FAILURE_FACTOR = 0.5
#: first Newton iterates of a1 (:meth:`_HHTRun.predict`)
PREDICTORS = ("split", "extrapolated")
#: below this many free coordinates the run multiplies by dense copies of M, C and K_J: a scipy.sparse
#: product costs ~15 us of dispatch whatever its size, most of it on small models (4-6 products a step;
#: docs/performance.md, "Fourth round")
DENSE_PRODUCTS_BELOW = 400


def _product_operator(A):
    """What the run multiplies by for A: A itself, or a dense copy below DENSE_PRODUCTS_BELOW."""
    if A is None or A.shape[0] >= DENSE_PRODUCTS_BELOW:
        return A
    return A.toarray() if sp.issparse(A) else np.asarray(A, dtype=float)


class HHTAlpha:
    """HHT-alpha integrator with error control and modified Newton (see the module docstring).

    Parameters (the names of ``[solver]`` keys where they exist)
    ----------
    alpha : in [-1/3, 0]; 0 is the trapezoidal rule, -1/3 the most dissipative. High-frequency
        spectral radius ``rho_inf = (1 + alpha) / (1 - alpha)``.
    rtol, atol : error tolerances of the displacement (weighted RMS norm).
    h_initial, h_min, h_max : step sizes (s).
    fixed_step : constant step ``h_initial``, no error control.
    rayleigh : (a_R, b_R) of ``C = a_R M + b_R K(q0)``.
    safety : factor of the step-size controller.
    max_newton : Newton iterations per step attempt (``[solver] max_newton``).
    newton_kappa : Newton stopping threshold relative to the error tolerance.
    refresh_iterations : a step needing this many iterations refreshes K for the next step.
    refresh_contraction : so does a step whose Newton contracted more slowly than this. Raise the three
        where a tangent costs many iterations (the 40 x 32 windIO blade: 20, 12, 0.9; Radau5 likewise
        asks for a larger THET when Jacobians are costly).
    refactor_ratio : re-factorise J with the old K when ``|h / h_J - 1|`` exceeds this.
    checkpoint_every : call ``checkpoint`` every this many accepted steps (and at the end); None (the
        default): every :data:`CHECKPOINT_SECONDS` of wall time.
    predictor : ``"split"`` (default): a1 = a_n, replaced by the split predictor where a_n leaves the
        step's residual above |Q_n|, if that is smaller; ``"extrapolated"``: a_n always (the driver before
        issue 15's benchmark); see :meth:`_HHTRun.predict`.
    """

    name = "hht"

    def __init__(
        self,
        alpha: float = -0.05,
        *,
        rtol: float = 1e-6,
        atol: float = 1e-6,
        h_initial: float = 1e-3,
        h_min: float = 1e-8,
        h_max: float = 1e-2,
        fixed_step: bool = False,
        rayleigh=(0.0, 0.0),
        safety: float = 0.9,
        max_newton: int = 8,
        newton_kappa: float = 0.01,
        refresh_iterations: int = 4,
        refresh_contraction: float = 0.5,
        refactor_ratio: float = 0.2,
        checkpoint_every: int | None = None,
        predictor: str = "split",
    ):
        self.alpha = check_range("solver.alpha", alpha, -1.0 / 3.0, 0.0)
        self.rtol = check_positive("solver.rtol", rtol)
        self.atol = check_positive("solver.atol", atol)
        self.h_initial = check_positive("solver.h_initial", h_initial)
        self.h_min = check_positive("solver.h_min", h_min)
        self.h_max = check_positive("solver.h_max", h_max)
        if self.h_min > self.h_max:
            raise InputError(
                f"solver.h_min = {self.h_min:g} is above solver.h_max = {self.h_max:g}; "
                "the step-size floor must not exceed the ceiling"
            )
        if not isinstance(fixed_step, (bool, np.bool_)):
            raise InputError(f"solver.fixed_step = {fixed_step!r} must be true or false")
        self.fixed_step = bool(fixed_step)
        if not isinstance(rayleigh, (list, tuple)) or len(rayleigh) != 2:
            raise InputError(f"solver.rayleigh = {rayleigh!r} must be a list of 2 numbers")
        self.rayleigh = tuple(check_range(f"solver.rayleigh[{i}]", r, 0.0, None) for i, r in enumerate(rayleigh))
        self.safety = check_range("solver.safety", safety, 0.0, 1.0, lo_open=True)
        self.max_newton = check_int("max_newton", max_newton, 1, 100)
        self.newton_kappa = check_positive("newton_kappa", newton_kappa)
        self.refresh_iterations = check_int("refresh_iterations", refresh_iterations, 1, 100)
        self.refresh_contraction = check_range("refresh_contraction", refresh_contraction, 0.0, 1.0)
        self.refactor_ratio = check_range("refactor_ratio", refactor_ratio, 0.0, None)
        self.checkpoint_every = None if checkpoint_every is None else check_int("checkpoint_every",
                                                                                checkpoint_every, 1)
        if predictor not in PREDICTORS:
            raise InputError(f"predictor = {predictor!r} is not one of {list(PREDICTORS)}")
        self.predictor = predictor
        a = self.alpha
        self.beta = (1.0 - a) ** 2 / 4.0
        self.gamma = (1.0 - 2.0 * a) / 2.0

    @classmethod
    def from_config(cls, cfg, **overrides) -> "HHTAlpha":
        """Build from a :class:`~ancf_taichi.config.SolverConfig` (``[solver]`` of a case file)."""
        kw = dict(
            alpha=cfg.alpha, rtol=cfg.rtol, atol=cfg.atol, h_initial=cfg.h_initial, h_min=cfg.h_min,
            h_max=cfg.h_max, fixed_step=cfg.fixed_step, rayleigh=tuple(cfg.rayleigh), safety=cfg.safety,
        )
        for key in ("max_newton", "refresh_iterations", "refresh_contraction"):
            if getattr(cfg, key, None) is not None:
                kw[key] = getattr(cfg, key)
        if getattr(cfg, "checkpoint_every", None) is not None:
            kw["checkpoint_every"] = cfg.checkpoint_every
        kw.update(overrides)
        return cls(**kw)

    @property
    def spectral_radius_infinity(self) -> float:
        return (1.0 + self.alpha) / (1.0 - self.alpha)

    # ----------------------------------------------------------------------------------------------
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
        """Integrate from ``(t0, q0, v0)`` (or from a checkpoint ``state``) to ``t_end``.

        Parameters
        ----------
        system : MechanicalSystem
        q0, v0 : (n,) initial coordinates and velocities (``None``: ``system.q0`` and zero); ignored
            when ``state`` is given.
        t_end : final time (s).
        output_times : sorted times in [t0, t_end] at which ``observer(t, q, v, a)`` is called
            (interpolated; the step size is not forced onto them).
        state : a dict passed earlier to ``checkpoint`` (or its npz round trip); the run continues from
            it and gives the same answer as the uninterrupted run.
        checkpoint : ``checkpoint(state)`` every ``checkpoint_every`` accepted steps, at the end and
            before a :class:`SolverError` is raised; ``state`` is a dict of numpy arrays and scalars.
        progress : ``progress(t, h)`` after every accepted step.

        Returns
        -------
        stats : dict, see docs/time_integration.md ("Statistics").
        """
        wall0 = _time.perf_counter()
        t0, t_end, times, M, Mf, C = prepare_run(system, self.name, state, t0, t_end, output_times, self.rayleigh)
        run = _HHTRun(self, system, M, Mf, C, times, observer, checkpoint, progress)
        if state is None:
            q, v = check_initial(system, q0, v0)
            run.start(t0, q, v)
        else:
            run.resume(state)
        run.march(t_end)
        stats = run.stats()
        stats["wall_time_s"] = _time.perf_counter() - wall0
        log.info(
            "HHT alpha = %g: t = %.6g s in %d steps (%d rejected by the error test, %d by Newton), "
            "%d Newton iterations, %d tangents, %d factorisations, numerical dissipation %.3g J, %.2f s",
            self.alpha, stats["t"], stats["steps"], stats["rejected_error"], stats["rejected_newton"],
            stats["newton_iterations"], stats["tangent_evaluations"], stats["factorisations"],
            stats["numerical_dissipation"], stats["wall_time_s"],
        )
        return stats


class _HHTRun:
    """One integration: the state, the counters and the iteration matrix."""

    def __init__(self, method: HHTAlpha, system, M, Mf, C, times, observer, checkpoint, progress):
        self.m = method
        self.s = system
        self.M, self.Mf, self.C = M, Mf, C
        self.M_op, self.C_op = _product_operator(M), _product_operator(C)  # for products only
        self.times = times
        self.observer = observer
        self.checkpoint = checkpoint
        self.clock = CheckpointClock(method.checkpoint_every)
        self.progress = progress
        self.count = dict.fromkeys(_COUNTERS, 0)
        # iteration matrix: K_J (tangent), h_J (step it was factorised for), its factor
        self.K_J = self.K_J_op = None
        self.h_J = None
        self.J = None
        self._J_last = None  # the last factor of J, whose analysis the next factorisation takes over
        self._J_sum = SparseSum()  # M + c_K K_J + c_C C on a fixed pattern
        self.K_fresh = False  # K_J evaluated at the current q_n
        self.need_tangent = True
        self.set_time = getattr(system, "set_time", None)  # optional: time-dependent constraints

    # --- state ------------------------------------------------------------------------------------
    def forces(self, q, v, t):
        if self.set_time is not None:
            self.set_time(t)
        qk = np.asarray(self.s.elastic_force(q), dtype=float)
        qe = np.asarray(self.s.external_force(q, t), dtype=float)
        self.count["force_evaluations"] += 1
        Q = qk + qe
        if self.C is not None:
            Q = Q - self.C_op @ v
        return Q, qe

    def kinetic(self, v):
        return 0.5 * float(v @ (self.M_op @ v))

    def damping_power(self, v):
        return 0.0 if self.C is None else float(v @ (self.C_op @ v))

    def start(self, t0, q, v):
        self.t0 = self.t = float(t0)
        self.q, self.v = q, v
        self.Q, self.Qe = self.forces(q, v, t0)
        self.a = self.Mf.solve(self.Q)
        if not np.all(np.isfinite(self.a)):
            raise SolverError(f"the initial acceleration at t = {t0:g} s is not finite")
        self.h = min(max(self.m.h_initial, self.m.h_min), self.m.h_max)
        self.h_fixed = self.m.h_initial
        self.h_newton = np.inf
        self.eta = 1.0  # no contraction measured yet (Radau5: FACCON = 1 at the start)
        self.last_rejected = False
        self.h_smallest, self.h_largest = np.inf, 0.0
        self.energy = Energy(self.kinetic(v), float(self.s.strain_energy(q)))
        # outputs at t0 itself: the initial state
        self.next_out = emit_outputs(self.times, 0, t0, t0, q, v, self.a, q, v, self.a, self.observer)
        self.count["outputs"] += self.next_out

    def as_state(self) -> dict:
        st = dict(
            integrator=self.m.name, version=STATE_VERSION, alpha=self.m.alpha, fixed_step=self.m.fixed_step,
            t0=self.t0, t=self.t, q=self.q.copy(), v=self.v.copy(), a=self.a.copy(), Q=self.Q.copy(),
            Qe=self.Qe.copy(), h=self.h, h_fixed=self.h_fixed, eta=self.eta, last_rejected=self.last_rejected,
            h_smallest=self.h_smallest, h_largest=self.h_largest, next_output=self.next_out,
            n_outputs=self.times.size, K_fresh=self.K_fresh, need_tangent=self.need_tangent,
            h_J=np.nan if self.h_J is None else self.h_J, h_newton=self.h_newton,
        )
        st.update({f"count_{k}": v for k, v in self.count.items()})
        st.update(self.energy.as_state())
        st.update(pack_matrix("K_J", self.K_J))
        return st

    def resume(self, st):
        if abs(float(st["alpha"]) - self.m.alpha) > 0.0 or bool(st["fixed_step"]) != self.m.fixed_step:
            raise InputError(
                f"the resume state was computed with alpha = {float(st['alpha']):g}, fixed_step = "
                f"{bool(st['fixed_step'])}; this integrator has alpha = {self.m.alpha:g}, "
                f"fixed_step = {self.m.fixed_step}"
            )
        self.t0, self.t = float(st["t0"]), float(st["t"])
        self.q = np.array(st["q"], dtype=float)
        self.v = np.array(st["v"], dtype=float)
        self.a = np.array(st["a"], dtype=float)
        self.Q = np.array(st["Q"], dtype=float)
        self.Qe = np.array(st["Qe"], dtype=float)
        self.h, self.h_fixed, self.eta = float(st["h"]), float(st["h_fixed"]), float(st["eta"])
        self.h_newton = float(st.get("h_newton", np.inf))
        self.last_rejected = bool(st["last_rejected"])
        self.h_smallest, self.h_largest = float(st["h_smallest"]), float(st["h_largest"])
        for k in _COUNTERS:
            self.count[k] = int(st.get(f"count_{k}", 0))
        self.energy = Energy.from_state(st)
        if int(st["n_outputs"]) == self.times.size:
            self.next_out = int(st["next_output"])
        else:
            self.next_out = int(np.searchsorted(self.times, self.t, side="right"))
        self.K_J = unpack_matrix("K_J", st)
        self.K_J_op = _product_operator(self.K_J)
        h_J = float(st["h_J"])
        self.h_J = None if np.isnan(h_J) else h_J
        self.K_fresh = bool(st["K_fresh"])
        self.need_tangent = bool(st["need_tangent"])
        if self.K_J is not None and self.h_J is not None:
            self.factor_J(self.h_J, count=False)

    # --- iteration matrix -------------------------------------------------------------------------
    def cannot_shrink(self, h) -> bool:
        """Fixed steps, or h at h_min: a Newton failure cannot be answered by a shorter step."""
        return self.m.fixed_step or h <= self.m.h_min * (1.0 + 1e-12)

    def refresh_tangent(self, h, q_at=None):
        """K at q_n and t_n; where h cannot shrink, at the predicted end of the step about to be taken,
        q_n + h v_n + h^2/2 a_n at t_n + h (the first Newton iterate), or at ``q_at``: nearer the
        solution, which matters where a stiff membrane turns during the step (docs/time_integration.md).
        Adaptive steps keep q_n: with the predicted-state tangent there, Kane's adaptive spin-up
        (8 elements) took fewer steps but ended 2 cm from the earlier runs and the reference (not pinned
        down; a suspect is the rate carried into the next steps' first iterations)."""
        if q_at is None and not self.cannot_shrink(h):
            t_at, q_at = self.t, self.q
        else:
            t_at = self.t + h
            if q_at is None:
                q_at = self.q + h * self.v + (0.5 * h * h) * self.a
        if self.set_time is not None:
            self.set_time(t_at)
        self.K_J = sp.csr_matrix(self.s.stiffness(q_at), dtype=float)
        self.K_J_op = _product_operator(self.K_J)
        self.count["tangent_evaluations"] += 1
        self.K_fresh = True
        self.need_tangent = False
        self.J = None

    def factor_J(self, h, count=True):
        m = self.m
        g = 1.0 + m.alpha
        A = self._J_sum((1.0, self.M), (g * m.beta * h * h, self.K_J),
                        (g * m.gamma * h, self.C))
        # the pattern of J does not change: the last factor's ordering and band layout (banded Cholesky)
        # or symbolic analysis (CHOLMOD) are reused
        self.J = self._J_last = SPDFactor(A, reuse=self._J_last)
        self.h_J = h
        if count:
            self.count["factorisations"] += 1

    def prepare_J(self, h):
        if self.need_tangent or self.K_J is None:
            self.refresh_tangent(h)
        if self.J is None or self.h_J is None or abs(h / self.h_J - 1.0) > self.m.refactor_ratio:
            self.factor_J(h)

    # --- one step attempt -----------------------------------------------------------------------------
    def predict(self, h, q_base, v_base):
        """First Newton iterate of a1 (docs/time_integration.md, "Predictor").

        ``"split"``: ``a_n + (I - J^-1 M) (a_lin - a_n)``, where ``a_lin`` is the step of the equations
        linearised about the current state with the iteration matrix's K, ``J a_lin = Q_n - (1 + alpha)
        (K (q_base - q_n) + C (v_base - v_n))``. ``I - J^-1 M`` keeps the linearised change only in the
        modes the step does not resolve (``beta (omega h)^2 >> 1``: there a_lin holds the stiff mode
        near its static position) and leaves the resolved ones at a_n. Two solves, no force call.
        ``"extrapolated"``: ``a1 = a_n``, which moves an unresolved mode by h^2/2 a_n and raises its
        force (omega h)^2 / 2 times.
        """
        if self.m.predictor == "extrapolated":
            return self.a.copy()
        g = 1.0 + self.m.alpha
        rhs = g * (self.K_J_op @ (q_base - self.q))
        if self.C is not None:
            rhs = rhs + g * (self.C_op @ (v_base - self.v))
        d = self.J.solve(self.Q - rhs) - self.a
        return self.a + d - self.J.solve(self.M_op @ d)

    def residual(self, a1, q_base, v_base, h, t1, alpha_Q):
        """(q1, v1, Q1, Qe1, R, |R|) of the Newton iterate a1: the step's end state (v1 None when the system
        is undamped: nothing here needs it), its forces and the HHT residual
        ``R = M a1 - (1 + alpha) Q1 + alpha Q_n`` with its norm (nan or inf where R is not
        finite, as np.linalg.norm); ``alpha_Q`` is the step's constant alpha Q_n."""
        m = self.m
        q1 = q_base + (m.beta * h * h) * a1
        v1 = None if self.C is None else v_base + (m.gamma * h) * a1  # the force's velocity: damping only
        Q1, Qe1 = self.forces(q1, v1, t1)
        R = self.M_op @ a1
        R -= (1.0 + m.alpha) * Q1
        R += alpha_Q
        return q1, v1, Q1, Qe1, R, math.sqrt(R @ R)

    def newton(self, h, t1, full=False):
        """Modified Newton on a1 (``full``: Newton, the tangent re-evaluated at every iterate). Returns
        (ok, (a1, q1, v1) or None, info).

        Where h can shrink the contraction is the one-step ratio and a slow or diverging iteration is
        given up at once (a shorter step is cheaper); where it cannot (fixed steps, h = h_min) the rate is
        measured over two iterations and no verdict is taken on the first ratio (see below)."""
        m = self.m
        be, ga = m.beta, m.gamma
        q, v, a = self.q, self.v, self.a
        q_base = q + h * v + (0.5 * h * h * (1.0 - 2.0 * be)) * a
        v_base = v + (h * (1.0 - ga)) * a
        w = m.atol + m.rtol * np.abs(q)
        n = q.size
        alpha_Q = m.alpha * self.Q  # the residual's constant part
        # first iterate a_n; the split predictor replaces it where a_n leaves the step far out of balance
        a1 = self.a.copy()
        dnorms = []
        patient = self.cannot_shrink(h)
        # first-iteration rate: the previous step's, unless J was factorised for another h
        eta = max(self.eta, UROUND) ** 0.8 if h == self.h_J else 1.0
        theta_max = 0.0
        rn = np.nan
        for k in range(m.max_newton):
            q1, v1, Q1, Qe1, R, rn = self.residual(a1, q_base, v_base, h, t1, alpha_Q)
            if k == 0 and m.predictor == "split" and not rn <= math.sqrt(self.Q @ self.Q):
                # |R(a_n)| above |Q_n|: a_n has driven unresolved stiff modes out of balance (their force
                # raised (omega h)^2 / 2 times); try the split predictor and keep the smaller residual
                # (the split's correction uses K_J, which turns against the motion where the tangent was
                # taken before a large rotation: there a_n can be the better start)
                a_s = self.predict(h, q_base, v_base)
                trial = self.residual(a_s, q_base, v_base, h, t1, alpha_Q)
                if trial[-1] < rn or not math.isfinite(rn):
                    a1, (q1, v1, Q1, Qe1, R, rn) = a_s, trial
                    self.count["split_predictions"] += 1
            if not math.isfinite(rn):
                return False, None, dict(reason="non-finite residual", residual=rn, iterations=k + 1)
            if full and k > 0:
                self.refresh_tangent(h, q1)
                self.factor_J(h)
            da = -self.J.solve(R)
            self.count["newton_iterations"] += 1
            a1 = a1 + da
            x = da / w
            dnorm = (be * h * h) * math.sqrt(float(x @ x) / n)
            if not math.isfinite(dnorm):
                return False, None, dict(reason="non-finite Newton increment", residual=rn, iterations=k + 1)
            dnorms.append(dnorm)
            if k > 0:
                # patient: the rate over the last two iterations once there are three increments, and no
                # verdict on the first ratio alone. The iteration error of modified Newton need not
                # shrink monotonically: where J couples stiff and soft directions that the motion has
                # turned against each other (a stiff membrane bending and turning: a spinning blade) the
                # one-step ratios alternate, e.g. 1.2 or 0.66, then 0.01, at a true rate near 0.07
                # (docs/time_integration.md); the two-step rate sees that.
                two = patient and k > 1
                verdict = k > 1 or not patient
                prev = dnorms[-3] if two else dnorms[-2]
                theta = (dnorm / prev) ** (0.5 if two else 1.0) if prev > 0.0 else 0.0
                theta_max = max(theta_max, theta)
                if verdict and theta >= 0.99:
                    return False, None, dict(
                        reason=f"Newton diverging (contraction {theta:.3g})", residual=rn, iterations=k + 1
                    )
                eta = theta / (1.0 - theta) if theta < 1.0 else np.inf
                left = m.max_newton - 1 - k
                if verdict and left > 0 and theta**left / (1.0 - theta) * dnorm > m.newton_kappa:
                    return False, None, dict(
                        reason=f"Newton too slow (contraction {theta:.3g})", residual=rn, iterations=k + 1
                    )
            if eta * dnorm <= m.newton_kappa or dnorm == 0.0:
                self.eta = eta
                q1 = q_base + (be * h * h) * a1
                v1 = v_base + (ga * h) * a1
                # the force at the accepted iterate, linearised from the last evaluated one: Q(q1) =
                # Q(q1 - dq) - K dq - C dv with the iteration matrix's K (a correction below the Newton
                # tolerance); saves the end-of-step force call, a third of the calls of a converged step
                dQ = self.K_J_op @ ((be * h * h) * da)
                if self.C is not None:
                    dQ = dQ + self.C_op @ ((ga * h) * da)
                return True, (a1, q1, v1), dict(iterations=k + 1, theta=theta_max, residual=rn,
                                                forces=(Q1 - dQ, Qe1))
        return False, None, dict(
            reason=f"no convergence in {m.max_newton} iterations", residual=rn, iterations=m.max_newton
        )

    # --- the time loop -------------------------------------------------------------------------------
    def march(self, t_end):
        m = self.m
        hmin_eps = m.h_min * (1.0 + 1e-12)
        while self.t < t_end:
            # step size for this attempt
            if m.fixed_step:
                k = self.count["steps"] + 1
                t1 = min(self.t0 + k * self.h_fixed, t_end)
                if t_end - t1 < 1e-12 * max(self.h_fixed, abs(t_end)):
                    t1 = t_end
                h = t1 - self.t
            else:
                h = self.h
                if self.t + h >= t_end - 1e-12 * max(h, abs(t_end)):
                    h = t_end - self.t
                    t1 = t_end
                else:
                    t1 = self.t + h
            self.prepare_J(h)
            ok, sol, info = self.newton(h, t1)
            if not ok:
                self.count["rejected_newton"] += 1
                if not self.K_fresh:
                    log.debug("t = %.6g: Newton failed with a stale tangent (%s); refreshing", self.t, info["reason"])
                    self.need_tangent = True
                    continue
                if m.fixed_step or h <= hmin_eps:
                    # h cannot shrink: Newton proper, the tangent at every iterate, before giving up
                    log.debug("t = %.6g: modified Newton failed at h = %.3g (%s); full Newton", self.t, h,
                              info["reason"])
                    ok, sol, info = self.newton(h, t1, full=True)
                    if not ok:
                        self.fail(h, info)
                    self.count["full_newton_steps"] += 1
            if not ok:
                self.h = max(NEWTON_FAILURE_FACTOR * h, m.h_min)
                self.h_newton = self.h
                self.last_rejected = True
                log.debug("t = %.6g: Newton failed at h = %.3g (%s); h -> %.3g", self.t, h, info["reason"], self.h)
                continue
            a1, q1, v1 = sol
            # local error estimate and step-size control
            if not m.fixed_step:
                w = m.atol + m.rtol * np.maximum(np.abs(self.q), np.abs(q1))
                e = (m.beta - 1.0 / 6.0) * h * h * (a1 - self.a)
                # filtered by J^-1 M (as Radau5 filters its estimate by (I - h gamma J)^-1): unchanged in
                # the resolved modes, divided by 1 + (1 + alpha) beta (omega h)^2 in the unresolved stiff
                # ones, whose Newton-residual noise would otherwise drive h down without end at alpha = 0
                e = self.J.solve(self.M_op @ e) / w
                err = math.sqrt(float(e @ e) / e.size)
                fac = 2.0 if err == 0.0 else min(2.0, max(0.2, m.safety * err ** (-1.0 / 3.0)))
                if err > 1.0:
                    if h > hmin_eps:
                        self.count["rejected_error"] += 1
                        self.h = max(h * min(fac, 0.9), m.h_min)
                        self.last_rejected = True
                        continue
                    self.count["accepted_at_h_min"] += 1
                    level = logging.WARNING if self.count["accepted_at_h_min"] == 1 else logging.DEBUG
                    log.log(level, "t = %.6g: error estimate %.3g > 1 accepted at h_min = %.3g s (counted "
                            "in stats['accepted_at_h_min'])", self.t, err, h)
                if self.last_rejected:
                    fac = min(fac, 1.0)
                if 1.0 <= fac <= 1.2:
                    fac = 1.0  # keep h (and the factorised iteration matrix)
                h_next = min(max(h * fac, m.h_min), m.h_max)
                # Newton's limit: with a fresh tangent the contraction grows like h^2 or faster (the
                # tangent's change over the step); steps beyond the limit fail and refresh the tangent
                if self.K_fresh and info["theta"] > 0.0:
                    self.h_newton = h * min(2.0, max(0.5, (NEWTON_RATE_GOAL / info["theta"]) ** 0.5))
                self.h_newton *= NEWTON_LIMIT_RELAX
                if h_next > self.h_newton:
                    h_next = max(self.h_newton, m.h_min)
                    if 1.0 <= h_next / h <= 1.2:
                        h_next = h
                if t1 == t_end and h < self.h:
                    h_next = max(h_next, min(self.h, m.h_max))  # a last step cut short keeps h
            self.accept(h, t1, a1, q1, v1, info)
            if not m.fixed_step:
                self.h = h_next
            if self.progress is not None:
                self.progress(self.t, h)
            if self.checkpoint is not None and self.clock.due(self.count["steps"], self.t >= t_end):
                self.checkpoint(self.as_state())

    def accept(self, h, t1, a1, q1, v1, info):
        Q1, Qe1 = info["forces"] if "forces" in info else self.forces(q1, v1, t1)
        dW = 0.5 * float((self.Qe + Qe1) @ (q1 - self.q))
        dD = 0.5 * h * (self.damping_power(self.v) + self.damping_power(v1))
        self.energy.update(lambda: self.kinetic(v1), strain_energy_at(self.s, q1, t1), dW, dD)
        t_old, q_old, v_old, a_old = self.t, self.q, self.v, self.a
        self.t, self.q, self.v, self.a, self.Q, self.Qe = t1, q1, v1, a1, Q1, Qe1
        self.K_fresh = False
        self.last_rejected = False
        self.count["steps"] += 1
        self.h_smallest = min(self.h_smallest, h)
        self.h_largest = max(self.h_largest, h)
        if info["iterations"] >= self.m.refresh_iterations or info["theta"] > self.m.refresh_contraction:
            self.need_tangent = True
        before = self.next_out
        self.next_out = emit_outputs(
            self.times, self.next_out, t_old, t1, q_old, v_old, a_old, q1, v1, a1, self.observer
        )
        self.count["outputs"] += self.next_out - before

    def fail(self, h, info):
        msg = (
            f"HHT: Newton did not converge at t = {self.t:.9g} s with step h = {h:.3g} s "
            f"(h_min = {self.m.h_min:.3g} s{', fixed step' if self.m.fixed_step else ''}): {info['reason']}; "
            f"residual |R| = {info['residual']:.3g} after {info['iterations']} iterations"
        )
        log.error("%s", msg)
        if self.checkpoint is not None:
            self.checkpoint(self.as_state())
        raise SolverError(msg)

    def stats(self) -> dict:
        st = {"integrator": self.m.name, "t": self.t}
        st.update(self.count)
        st.update(
            h_last=self.h, h_smallest=self.h_smallest if self.count["steps"] else float("nan"),
            h_largest=self.h_largest if self.count["steps"] else float("nan"),
            alpha=self.m.alpha, spectral_radius_infinity=self.m.spectral_radius_infinity,
        )
        st.update(self.energy.report())
        return st
