"""Static equilibrium ``Q_k(q) + lam Q_e(q) = 0`` (paper Sec. 5, Eq. 27 without inertia).

Three ways to get there:

* **linear**: one solve ``K(q0) dq = lam_max Q_e(q0)`` (the residual recorded for it is the nonlinear
  one at the linear solution, a measure of how nonlinear the response is);
* **load control** (default): Newton-Raphson at fixed load factor ``lam`` with an adaptive load
  increment: a tangent predictor ``dq = d_lam K^-1 Q_e`` from the last converged state, Newton
  corrections ``K(q) dq = Q_k + lam Q_e`` with a fresh tangent every iteration, the increment cut in
  half on failure and grown by 1.5 on quick convergence (never above the nominal ``max_load_factor /
  load_steps``). A step also fails when its predictor is more than 3 times longer than the last
  converged step (softening), when a Newton iterate has a tangent that is not positive definite,
  when a correction is longer than the predictor, or when, from a soft state (S_p < 0.25), the
  converged increment is more than 1.5 times longer than its predictor: these mean that the iterates
  are leaving the stable branch (snap-through to a distant branch would otherwise be taken silently). When the increment cannot grow past a load factor
  and the structure has softened (current stiffness parameter S_p small) or lost positive
  definiteness, a **limit point** is reported: the result carries the path so far, ``limit_point``
  (the last converged load factor) and ``reason``;
* **arc length** (Crisfield's cylindrical method, spherical with ``psi > 0``): the load factor
  becomes an unknown and the constraint ``|Dq|^2 + psi^2 D_lam^2 |t0|^2 = Dl^2`` lets the path pass
  limit points, up to ``max_load_factor`` or a step budget. ``t0 = K(q0)^-1 Q_e`` scales the load
  term to a length (``psi = 1``: load and displacement weigh alike at the start); the root of the
  quadratic for the load correction is the one closest in direction to the current increment; the
  first arc length is the predictor length of the first nominal load increment, later ones adapt to
  5 iterations per step (factor in [0.5, 2], at most twice the first).

Convergence: ``|Q_k + lam Q_e| <= tolerance * max(|Q_k|, |lam Q_e|, 1e-2 |Q_e|)`` (Euclidean norms), or,
after at least one Newton correction, ``|Q_k + lam Q_e| <= ROUNDING_FACTOR * rho`` where ``rho`` is the
rounding level of the elastic force at the start (:func:`~ancf_taichi.solvers.system.force_rounding`:
the force change for a one-ulp move of every coordinate). The second test matters only where the tolerance asks for less than double precision
can give: stiff, narrow elements far from the origin (a windIO blade's trailing-edge panel 5 mm wide
under 0.1 m of laminate, 100 m from the root, has a rounding level near 1e-6 |Q_e|, so that at small
load factors ``1e-2 |Q_e| * 1e-6`` was out of reach and Newton "failed" at a residual that was pure
rounding). On the NACA blades and plates the level is below 1e-12 |Q_e| and the test never decides.
The current stiffness parameter (Bergan) is ``S_p = k(q) / k(q0)`` with ``k = t.Q_e / t.t`` and
``t = K^-1 Q_e``: 1 at the start, above 1 for stiffening, 0 at a limit point.
"""
from __future__ import annotations

import logging
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..errors import InputError, SolverError, check_int, check_positive
from .linalg import SPDFactor
from .system import check_system, force_rounding

log = logging.getLogger(__name__)

#: the ``[solver]`` keys (SolverConfig fields) that are keyword arguments of :func:`solve_static`
CONFIG_KEYS = ("load_steps", "max_iterations", "tolerance", "linear", "arc_length", "max_load_factor")

#: the limit-point verdict needs S_p below this (or a tangent that lost positive definiteness)
SOFT_STIFFNESS_PARAMETER = 0.25
#: a load-control predictor may be at most this many times longer than the last converged step
PREDICTOR_GROWTH = 3.0
#: from a soft state (S_p < SOFT_STIFFNESS_PARAMETER) a converged load-control increment may be at most
#: this many times longer than its predictor: a longer one has jumped across a limit point to a distant
#: branch (on the stable branch below a limit point the ratio stays below 2 and falls to 1 as the
#: increment is cut)
JUMP_RATIO = 1.5
#: equilibrium is accepted at this multiple of the elastic force's rounding level (solvers/system.py)
ROUNDING_FACTOR = 10.0


@dataclass
class StaticResult:
    """Equilibrium path and solver statistics.

    path : list of (load factor, q) of the converged states, starting at (0, q_start)
    converged : True when ``max_load_factor`` was reached
    limit_point : load factor of the detected limit point (None when none was met)
    reason : one line saying why the analysis stopped
    """

    path: list = field(default_factory=list)
    converged: bool = False
    limit_point: float | None = None
    reason: str = ""
    iterations: int = 0
    tangent_evaluations: int = 0
    factorisations: int = 0
    steps: int = 0
    rejected_steps: int = 0
    residuals: list = field(default_factory=list)
    #: rounding level of Q_k at the start over |Q_e| (the residual floor of double precision)
    rounding_level: float = 0.0
    stable: list = field(default_factory=list)
    stiffness_parameter: list = field(default_factory=list)

    @property
    def load_factors(self) -> np.ndarray:
        return np.array([lam for lam, _ in self.path])

    @property
    def load_factor(self) -> float:
        return float(self.path[-1][0])

    @property
    def q(self) -> np.ndarray:
        """Coordinates of the last converged state."""
        return self.path[-1][1]

    def states(self) -> np.ndarray:
        """(n_points, n) array of the path's coordinates."""
        return np.array([q for _, q in self.path])


class _Fail(Exception):
    def __init__(self, reason, residual=float("nan"), unstable=False):
        super().__init__(reason)
        self.reason = reason
        self.residual = residual
        self.unstable = unstable


def solve_static(
    system,
    *,
    load_steps: int = 10,
    max_iterations: int = 30,
    tolerance: float = 1e-8,
    linear: bool = False,
    arc_length: bool = False,
    max_load_factor: float = 1.0,
    on_step: Callable | None = None,
    q_start=None,
    time: float = 0.0,
    max_steps: int | None = None,
    min_increment: float | None = None,
    psi: float = 0.0,
) -> StaticResult:
    """Solve ``Q_k(q) + lam Q_e(q, time) = 0`` for lam from 0 to ``max_load_factor``.

    Parameters
    ----------
    system : a :class:`~ancf_taichi.solvers.system.MechanicalSystem`
    load_steps : nominal number of equal load increments (the largest increment is
        ``max_load_factor / load_steps``); with ``arc_length`` the first increment sets the arc length.
    max_iterations : Newton iterations per step before the step counts as failed.
    tolerance : relative residual tolerance (see the module docstring).
    linear : one linear solve with the reference tangent instead.
    arc_length : follow the path past limit points (Crisfield).
    max_load_factor : target load factor.
    on_step : ``on_step(load_factor, q, info)`` after every converged step; ``info`` is a dict with
        step, iterations, residual, increment, stiffness_parameter, positive_definite.
    q_start : starting coordinates (default ``system.q0``), taken as converged at lam = 0.
    time : the time passed to ``external_force``.
    max_steps : budget of attempted steps (default ``50 * load_steps + 50``).
    min_increment : smallest load increment before load control gives up (default
        ``1e-4 * max_load_factor / load_steps``); for arc length, the smallest arc length is
        ``min_increment / (max_load_factor / load_steps)`` times the first.
    psi : weight of the load term in the arc-length constraint (0: cylindrical).

    Returns
    -------
    StaticResult

    Raises
    ------
    InputError for bad parameters; SolverError when Newton fails at the smallest increment without a
    sign of a limit point (the message names the load factor and the residual; ``exc.result`` holds
    the path so far).
    """
    check_system(system)
    load_steps = check_int("solver.load_steps", load_steps, 1)
    max_iterations = check_int("solver.max_iterations", max_iterations, 1)
    tolerance = check_positive("solver.tolerance", tolerance)
    max_load_factor = check_positive("solver.max_load_factor", max_load_factor)
    if linear and arc_length:
        raise InputError("solver.linear and solver.arc_length cannot both be true")
    psi = float(psi)
    if psi < 0.0:
        raise InputError(f"psi = {psi:g} must not be negative")
    dlam0 = max_load_factor / load_steps
    if max_steps is None:
        max_steps = 50 * load_steps + 50
    max_steps = check_int("max_steps", max_steps, 1)
    if min_increment is None:
        min_increment = 1e-4 * dlam0
    min_increment = check_positive("min_increment", min_increment)
    solver = _Static(system, max_iterations, tolerance, float(time), on_step)
    q = np.array(system.q0 if q_start is None else q_start, dtype=float)
    if q.shape != (system.n,):
        raise InputError(f"q_start has shape {q.shape}, expected ({system.n},)")
    if linear:
        return solver.linear(q, max_load_factor)
    if arc_length:
        return solver.arc_length(q, dlam0, max_load_factor, max_steps, min_increment / dlam0, psi)
    return solver.load_control(q, dlam0, max_load_factor, max_steps, min_increment)


class _Static:
    def __init__(self, system, max_iterations, tolerance, time, on_step):
        self.s = system
        self.max_iterations = max_iterations
        self.tol = tolerance
        self.t = time
        self.on_step = on_step
        self.res = StaticResult()
        self.k_ref = None
        self.floor = 0.0

    # --- evaluations ------------------------------------------------------------------------------
    def factor(self, q):
        K = self.s.stiffness(q)
        self.res.tangent_evaluations += 1
        F = SPDFactor(K)
        self.res.factorisations += 1
        return F

    def forces(self, q):
        qk = np.asarray(self.s.elastic_force(q), dtype=float)
        qe = np.asarray(self.s.external_force(q, self.t), dtype=float)
        return qk, qe

    def residual(self, q, lam):
        qk, qe = self.forces(q)
        r = qk + lam * qe
        rn = float(np.linalg.norm(r))
        scale = max(float(np.linalg.norm(qk)), abs(lam) * float(np.linalg.norm(qe)), 1e-2 * self.f_ref)
        return r, qe, rn, rn / scale

    def accepted(self, rn: float, rel: float, corrected: bool) -> bool:
        """Equilibrium: the relative test, or (after at least one Newton correction, so that a predictor
        is never taken as it is) the residual within ROUNDING_FACTOR times the rounding level."""
        return rel <= self.tol or (corrected and rn <= self.floor)

    def stiffness_parameter(self, F, qe):
        t = F.solve(qe)
        k = float(t @ qe) / max(float(t @ t), 1e-300)
        if self.k_ref is None:
            self.k_ref = k
        return k / self.k_ref if self.k_ref else float("nan"), t

    def record(self, lam, q, iters, rel, pd, sp_, extra=None):
        res = self.res
        res.path.append((float(lam), q.copy()))
        res.residuals.append(rel)
        res.stable.append(pd)
        res.stiffness_parameter.append(sp_)
        if len(res.path) > 1:
            res.steps += 1
            log.info(
                "static step %d: lam = %.6g, %d iterations, |r|/|f| = %.2e, S_p = %.4f%s",
                res.steps, lam, iters, rel, sp_, "" if pd else ", tangent NOT positive definite",
            )
            if self.on_step is not None:
                info = dict(
                    step=res.steps, iterations=iters, residual=rel, stiffness_parameter=sp_,
                    positive_definite=pd,
                )
                if extra:
                    info.update(extra)
                self.on_step(float(lam), q.copy(), info)

    def start(self, q):
        """The load's scale and the rounding level at q; returns (Q_k, Q_e) there."""
        qk, qe = self.forces(q)
        self.f_ref = float(np.linalg.norm(qe))
        rho = force_rounding(self.s, q, f0=qk)
        self.floor = ROUNDING_FACTOR * rho
        self.res.rounding_level = rho / self.f_ref if self.f_ref > 0.0 else 0.0
        if self.floor > self.tol * 1e-2 * self.f_ref:
            log.info("static: the elastic force's rounding level is %.2e |Q_e|; equilibrium is accepted at "
                     "%g times it where the tolerance asks for less", self.res.rounding_level, ROUNDING_FACTOR)
        return qk, qe

    # --- linear -------------------------------------------------------------------------------------
    def linear(self, q0, lam):
        qk, qe = self.start(q0)
        F = self.factor(q0)
        q = q0 + F.solve(qk + lam * qe)
        res = self.res
        res.path.append((0.0, q0.copy()))
        res.residuals.append(0.0)
        res.stable.append(F.positive_definite)
        res.stiffness_parameter.append(1.0)
        _, _, _, rel = self.residual(q, lam)
        self.record(lam, q, 1, rel, F.positive_definite, 1.0)
        res.iterations = 1
        res.converged = True
        res.reason = "linear solution K(q0) dq = lam Q_e"
        return res

    # --- Newton at fixed load ---------------------------------------------------------------------
    def newton(self, q, lam, pred_len, require_pd=True):
        """Newton corrections at fixed lam from q. Returns (q, iterations, rel residual, last factor)."""
        F = None
        r, qe, rn, rel = self.residual(q, lam)
        rel0 = rel
        for it in range(1, self.max_iterations + 1):
            if not np.isfinite(rn):
                raise _Fail(f"non-finite residual at iteration {it - 1}", rn)
            if self.accepted(rn, rel, it > 1):
                return q, it - 1, rel, F
            F = self.factor(q)
            self.res.iterations += 1
            if require_pd and not F.positive_definite:
                raise _Fail(
                    f"tangent not positive definite at iteration {it} "
                    f"({F.negative_pivots} negative pivots)", rel, unstable=True,
                )
            dq = F.solve(r)
            dn = float(np.linalg.norm(dq))
            if require_pd and pred_len > 0.0 and dn > pred_len:
                raise _Fail(
                    f"Newton correction {dn:.3g} longer than the predictor {pred_len:.3g} "
                    "(iterates leaving the branch)", rel, unstable=True,
                )
            q = q + dq
            r, qe, rn, rel = self.residual(q, lam)
            log.debug("  Newton %d at lam = %.6g: |dq| = %.3e, |r|/|f| = %.3e", it, lam, dn, rel)
            if it >= 3 and rel > 1e6 * max(rel0, self.tol):
                raise _Fail(f"Newton diverging (relative residual {rel:.3g})", rel)
        if np.isfinite(rn) and self.accepted(rn, rel, True):
            return q, self.max_iterations, rel, F
        raise _Fail(f"no convergence in {self.max_iterations} iterations", rel)

    # --- load control -------------------------------------------------------------------------------
    def load_control(self, q, dlam0, lam_max, max_steps, min_increment):
        res = self.res
        _, qe = self.start(q)
        if self.f_ref == 0.0:
            res.path.append((0.0, q.copy()))
            res.residuals.append(0.0)
            res.stable.append(True)
            res.stiffness_parameter.append(1.0)
            res.converged = True
            res.reason = "no external load: the start is the equilibrium"
            return res
        lam = 0.0
        F = self.factor(q)
        pd = F.positive_definite
        sp_, t = self.stiffness_parameter(F, qe)
        self.record(0.0, q, 0, self.residual(q, 0.0)[3], pd, sp_)
        if not pd:
            res.limit_point = 0.0
            res.reason = (
                f"the tangent at the start is not positive definite ({F.negative_pivots} negative "
                "pivots): no stable equilibrium to follow under load control"
            )
            return res
        dlam = dlam0
        prev_len = None
        attempts = 0
        last_fail = None
        unstable_seen = False
        while lam < lam_max * (1.0 - 1e-12):
            if attempts >= max_steps:
                res.reason = f"step budget of {max_steps} attempts spent at lam = {lam:.6g}"
                return res
            attempts += 1
            lam_try = min(lam + dlam, lam_max)
            step = lam_try - lam
            dq_pred = step * t
            pred_len = float(np.linalg.norm(dq_pred))
            try:
                if prev_len is not None and pred_len > PREDICTOR_GROWTH * prev_len:
                    raise _Fail(
                        f"predictor displacement {pred_len:.3g} exceeds {PREDICTOR_GROWTH:g} x the "
                        f"last step's {prev_len:.3g} (the structure is softening)"
                    )
                q_new, iters, rel, F_new = self.newton(q + dq_pred, lam_try, pred_len)
                inc_len = float(np.linalg.norm(q_new - q))
                if sp_ < SOFT_STIFFNESS_PARAMETER and inc_len > JUMP_RATIO * pred_len:
                    raise _Fail(
                        f"converged increment {inc_len:.3g} is {inc_len / pred_len:.3g} x its predictor "
                        f"from a soft state (S_p = {sp_:.3g}): a jump across a limit point", rel,
                        unstable=True,
                    )
            except _Fail as fail:
                res.rejected_steps += 1
                last_fail = fail
                unstable_seen = unstable_seen or fail.unstable
                log.info(
                    "static step at lam = %.6g (d lam = %.3g) failed: %s; cutting the increment",
                    lam_try, step, fail.reason,
                )
                dlam = 0.5 * step
                if dlam < min_increment:
                    return self._stalled(lam, lam_try, last_fail, unstable_seen, min_increment)
                continue
            prev_len = float(np.linalg.norm(q_new - q))
            lam, q = lam_try, q_new
            if F_new is None:  # converged on the predictor
                F_new = F
            F = F_new
            pd = F.positive_definite
            _, qe = self.forces(q)
            sp_, t = self.stiffness_parameter(F, qe)
            self.record(lam, q, iters, rel, pd, sp_, dict(increment=step))
            if iters <= 4:
                dlam = min(1.5 * step, dlam0)
            elif iters >= 8:
                dlam = 0.7 * step
            else:
                dlam = step
            unstable_seen = False
        res.converged = True
        res.reason = f"reached lam = {lam:.6g} in {res.steps} steps"
        return res

    def _stalled(self, lam, lam_try, fail, unstable_seen, min_increment):
        res = self.res
        sp_ = res.stiffness_parameter[-1]
        if unstable_seen or sp_ < SOFT_STIFFNESS_PARAMETER:
            res.limit_point = float(lam)
            res.reason = (
                f"limit point: the load increment cannot grow past lam = {lam:.6g} (smallest "
                f"increment {min_increment:.3g}; last attempt: {fail.reason}; stiffness parameter "
                f"S_p = {sp_:.4f}); use arc_length = true to follow the path past it"
            )
            log.warning("%s", res.reason)
            return res
        res.reason = (
            f"Newton failed at load factor lam = {lam_try:.6g} (last converged "
            f"lam = {lam:.6g}) with relative residual {fail.residual:.3g}: {fail.reason}"
        )
        err = SolverError(res.reason)
        err.result = res
        raise err

    # --- arc length (Crisfield) ---------------------------------------------------------------------
    def arc_length(self, q, dlam0, lam_max, max_steps, min_ratio, psi):
        res = self.res
        _, qe = self.start(q)
        if self.f_ref == 0.0:
            return self.load_control(q, dlam0, lam_max, max_steps, min_ratio * dlam0)
        lam = 0.0
        F = self.factor(q)
        sp_, t = self.stiffness_parameter(F, qe)
        self.record(0.0, q, 0, self.residual(q, 0.0)[3], F.positive_definite, sp_)
        # load term of the constraint scaled by the initial displacement per unit load |t0|^2
        f2 = float(t @ t)
        dl0 = dlam0 * float(np.sqrt(t @ t + psi**2 * f2))
        dl, dl_min, dl_max = dl0, min_ratio * dl0, 2.0 * dl0
        dq_prev, dlam_prev = None, 1.0
        attempts = 0
        first_unstable = None
        rising = True
        target_iters = 5
        while True:
            if lam >= lam_max * (1.0 - 1e-12):
                res.converged = True
                res.reason = f"reached lam = {lam:.6g} in {res.steps} arc-length steps"
                break
            if attempts >= max_steps:
                res.reason = f"step budget of {max_steps} arc-length steps spent at lam = {lam:.6g}"
                break
            attempts += 1
            # predictor along the tangent, in the direction of the previous step
            tt = float(t @ t) + psi**2 * f2
            sign = 1.0
            if dq_prev is not None:
                dot = float(dq_prev @ t) + psi**2 * dlam_prev * f2
                sign = 1.0 if dot >= 0.0 else -1.0
            dlam_inc = sign * dl / np.sqrt(tt)
            dq_inc = dlam_inc * t
            try:
                dq_inc, dlam_inc, iters, rel, F_new = self._arc_corrector(q, lam, dq_inc, dlam_inc, dl, psi, f2)
                if dq_prev is not None and float(dq_inc @ dq_prev) + psi**2 * dlam_inc * dlam_prev * f2 < 0.0:
                    raise _Fail("the step reversed the direction of the path")
            except _Fail as fail:
                res.rejected_steps += 1
                log.info("arc-length step (Dl = %.3g) failed: %s; halving", dl, fail.reason)
                dl *= 0.5
                if dl < dl_min:
                    res.reason = (
                        f"arc length fell below {dl_min:.3g} at lam = {lam:.6g} (last attempt: "
                        f"{fail.reason}, relative residual {fail.residual:.3g})"
                    )
                    err = SolverError(res.reason)
                    err.result = res
                    raise err from None
                continue
            q_old, lam_old = q, lam
            q, lam = q + dq_inc, lam + dlam_inc
            F = F_new if F_new is not None else F
            pd = F.positive_definite
            _, qe = self.forces(q)
            sp_, t = self.stiffness_parameter(F, qe)
            if lam > lam_max:  # finish on the target load by a load-controlled correction
                s = (lam_max - lam_old) / (lam - lam_old)
                try:
                    q_fin, it2, rel2, F2 = self.newton(q_old + s * (q - q_old), lam_max, 0.0, require_pd=False)
                    q, lam, iters, rel = q_fin, lam_max, iters + it2, rel2
                    if F2 is not None:
                        F = F2
                        pd = F.positive_definite
                except _Fail as fail:
                    log.info("final load-controlled correction to lam = %.6g failed: %s", lam_max, fail.reason)
            self.record(lam, q, iters, rel, pd, sp_, dict(increment=dlam_inc, arc_length=dl))
            if not pd and first_unstable is None:
                first_unstable = len(res.path) - 1
            if rising and dlam_inc < 0.0 and res.limit_point is None and len(res.path) >= 3:
                res.limit_point = self._peak()
                log.info("limit point passed: lam_max on the path ~ %.6g", res.limit_point)
            rising = dlam_inc >= 0.0
            dq_prev, dlam_prev = dq_inc, dlam_inc
            dl = float(np.clip(dl * np.sqrt(target_iters / max(iters, 1)), 0.5 * dl, 2.0 * dl))
            dl = min(dl, dl_max)
        if res.limit_point is None and first_unstable is not None:
            res.limit_point = res.path[max(first_unstable - 1, 0)][0]
        return res

    def _peak(self):
        """Largest load factor so far, refined by a parabola through the three points around it."""
        lams = np.array([lam for lam, _ in self.res.path])
        qs = np.array([q for _, q in self.res.path])
        i = int(np.argmax(lams))
        if 0 < i < len(lams) - 1:
            s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(qs[i - 1 : i + 2], axis=0), axis=1))])
            c = np.polyfit(s, lams[i - 1 : i + 2], 2)
            if c[0] < 0.0:
                peak = c[2] - c[1] ** 2 / (4.0 * c[0])
                if lams[i] <= peak <= lams[i] * (1.0 + 0.1) + 1e-300:
                    return float(peak)
        return float(lams[i])

    def _arc_corrector(self, q, lam, dq, dlam, dl, psi, f2):
        F = None
        r, qe, rn, rel = self.residual(q + dq, lam + dlam)
        for it in range(1, self.max_iterations + 1):
            if not np.isfinite(rn):
                raise _Fail(f"non-finite residual at iteration {it - 1}", rn)
            if self.accepted(rn, rel, it > 1):
                return dq, dlam, it - 1, rel, F
            F = self.factor(q + dq)
            self.res.iterations += 1
            dq_r = F.solve(r)
            dq_t = F.solve(qe)
            a = dq + dq_r
            c1 = float(dq_t @ dq_t) + psi**2 * f2
            c2 = 2.0 * float(a @ dq_t) + 2.0 * psi**2 * dlam * f2
            c3 = float(a @ a) + psi**2 * dlam**2 * f2 - dl**2
            disc = c2 * c2 - 4.0 * c1 * c3
            if disc < 0.0:
                raise _Fail("complex roots of the arc-length constraint", rel)
            sq = np.sqrt(disc)
            best = None
            for d in ((-c2 + sq) / (2.0 * c1), (-c2 - sq) / (2.0 * c1)):
                cand = a + d * dq_t
                score = float(cand @ dq) + psi**2 * (dlam + d) * dlam * f2
                if best is None or score > best[0]:
                    best = (score, cand, d)
            dq, dlam = best[1], dlam + best[2]
            r, qe, rn, rel = self.residual(q + dq, lam + dlam)
        if np.isfinite(rn) and self.accepted(rn, rel, True):
            return dq, dlam, self.max_iterations, rel, F
        raise _Fail(f"no convergence in {self.max_iterations} iterations", rel)
