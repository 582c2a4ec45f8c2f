"""Bookkeeping shared by the time integrators (solvers/hht.py, solvers/explicit.py): output times and
their interpolation, checkpoint timing and state, the energy balance, the mass factor, input checks.

One idea: what every integrator does around its scheme; the schemes themselves live in their modules.
"""
from __future__ import annotations

import time as _time

import numpy as np
import scipy.sparse as sp

from ..errors import InputError, check_finite, check_positive
from .linalg import SPDFactor

#: wall time between checkpoints where no step count is given (``checkpoint_every``)
CHECKPOINT_SECONDS = 10.0
STATE_VERSION = 1

_COUNTERS = (
    "steps", "rejected_error", "rejected_newton", "newton_iterations", "force_evaluations",
    "tangent_evaluations", "factorisations", "accepted_at_h_min", "outputs", "full_newton_steps",
    "split_predictions",
)


class CheckpointClock:
    """When to checkpoint: every ``every`` steps, or (``every`` None) every ``seconds`` of wall time from
    the start; always at the end (and, the integrators' own rule, before a SolverError). A short run
    writes its state once, not every 100 steps (each checkpoint rewrites the growing histories with an
    fsync: 81 writes were a tenth of the default run); a crash or Ctrl-C loses at most ``seconds`` of the
    integration for a resume (Ctrl-C still writes the outputs recorded so far)."""

    def __init__(self, every: int | None, seconds: float = CHECKPOINT_SECONDS):
        self.every, self.seconds = every, seconds
        self.last = _time.perf_counter()

    def due(self, steps: int, at_end: bool) -> bool:
        if self.every is not None:
            return at_end or steps % self.every == 0
        now = _time.perf_counter()
        if at_end or now - self.last >= self.seconds:
            self.last = now
            return True
        return False


def output_grid(t0: float, t_end: float, dt_output: float) -> np.ndarray:
    """Output times ``t0, t0 + dt, ..., t_end`` (t_end always included)."""
    t0 = check_finite("t0", t0)
    t_end = check_finite("solver.t_end", t_end)
    dt_output = check_positive("solver.dt_output", dt_output)
    if t_end <= t0:
        raise InputError(f"solver.t_end = {t_end:g} must be after the start time t0 = {t0:g}")
    n = int(np.floor((t_end - t0) / dt_output + 1e-9))
    times = t0 + dt_output * np.arange(n + 1)
    if t_end - times[-1] > 1e-9 * dt_output:
        times = np.append(times, t_end)
    else:
        times[-1] = t_end
    return times


def check_times(t0, t_end, output_times) -> tuple[float, float, np.ndarray]:
    t0 = check_finite("t0", t0)
    t_end = check_finite("solver.t_end", t_end)
    if t_end <= t0:
        raise InputError(f"solver.t_end = {t_end:g} must be after the start time t0 = {t0:g}")
    if output_times is None:
        times = np.empty(0)
    else:
        times = np.atleast_1d(np.asarray(output_times, dtype=float))
        if times.ndim != 1:
            raise InputError(f"output_times must be one-dimensional, got shape {times.shape}")
        if not np.all(np.isfinite(times)):
            raise InputError("output_times must be finite")
        if times.size and np.any(np.diff(times) < 0.0):
            raise InputError("output_times must be sorted in increasing order")
        slack = 1e-12 * max(abs(t_end), abs(t0), t_end - t0)
        if times.size and (times[0] < t0 - slack or times[-1] > t_end + slack):
            raise InputError(
                f"output_times run from {times[0]:g} to {times[-1]:g}, outside [t0, t_end] = "
                f"[{t0:g}, {t_end:g}]"
            )
    return t0, t_end, times


def hermite(s: float, h: float, y0, dy0, y1, dy1) -> np.ndarray:
    """Cubic Hermite interpolant at ``s = (t - t0) / h`` in [0, 1] from values and slopes at both ends."""
    s2, s3 = s * s, s * s * s
    h00 = 2.0 * s3 - 3.0 * s2 + 1.0
    h10 = s3 - 2.0 * s2 + s
    h01 = -2.0 * s3 + 3.0 * s2
    h11 = s3 - s2
    return h00 * y0 + (h10 * h) * dy0 + h01 * y1 + (h11 * h) * dy1


def emit_outputs(times, next_out, t_a, t_b, qa, va, aa, qb, vb, ab, observer) -> int:
    """Call ``observer`` at the output times in (t_a, t_b] (by interpolation); return the next index."""
    h = t_b - t_a
    eps = 1e-12 * max(h, abs(t_b))
    while next_out < times.size and times[next_out] <= t_b + eps:
        tau = float(times[next_out])
        s = min(max((tau - t_a) / h, 0.0), 1.0) if h > 0 else 1.0
        if s == 1.0:
            q, v, a = qb.copy(), vb.copy(), ab.copy()
        else:
            q = hermite(s, h, qa, va, qb, vb)
            v = hermite(s, h, va, aa, vb, ab)
            a = (1.0 - s) * aa + s * ab
        if observer is not None:
            observer(tau, q, v, a)
        next_out += 1
    return next_out


def pack_matrix(prefix: str, K) -> dict:
    """A sparse matrix as plain arrays (npz-able); an absent matrix as empty arrays."""
    if K is None:
        return {f"{prefix}_data": np.empty(0), f"{prefix}_indices": np.empty(0, dtype=np.int64),
                f"{prefix}_indptr": np.empty(0, dtype=np.int64), f"{prefix}_shape": np.zeros(2, dtype=np.int64)}
    K = sp.csr_matrix(K)
    return {f"{prefix}_data": K.data.copy(), f"{prefix}_indices": K.indices.astype(np.int64),
            f"{prefix}_indptr": K.indptr.astype(np.int64), f"{prefix}_shape": np.array(K.shape, dtype=np.int64)}


def unpack_matrix(prefix: str, state) -> sp.csr_matrix | None:
    shape = tuple(int(x) for x in np.asarray(state[f"{prefix}_shape"]))
    if shape == (0, 0):
        return None
    return sp.csr_matrix(
        (np.asarray(state[f"{prefix}_data"], dtype=float), np.asarray(state[f"{prefix}_indices"]),
         np.asarray(state[f"{prefix}_indptr"])), shape=shape,
    )


def mass_factor(system, M):
    """The system's own factor of M if it offers one (``mass_factor()``), else a new SPDFactor; either
    must be a Cholesky factor."""
    getter = getattr(system, "mass_factor", None)
    F = getter() if callable(getter) else None
    if F is None:
        F = SPDFactor(M)
    if not getattr(F, "positive_definite", True):
        raise InputError(
            f"the mass matrix is not positive definite ({F.negative_pivots} negative pivots); "
            "check the density, thickness and constraints"
        )
    return F


def check_initial(system, q0, v0):
    n = int(system.n)
    q0 = np.array(system.q0 if q0 is None else q0, dtype=float)
    v0 = np.zeros(n) if v0 is None else np.array(v0, dtype=float)
    if q0.shape != (n,) or v0.shape != (n,):
        raise InputError(f"q0 {q0.shape} and v0 {v0.shape} must both have shape ({n},)")
    if not (np.all(np.isfinite(q0)) and np.all(np.isfinite(v0))):
        raise InputError("q0 and v0 must be finite")
    return q0, v0


def prepare_run(system, integrator: str, state, t0, t_end, output_times, rayleigh):
    """What every integrator sets up before its first step: the system's contract checked, the start
    time (a resumed ``state``'s own), the output grid, M (sparse), its factor and the Rayleigh damping
    ``C = a M + b K(q0)`` (None when undamped). Returns (t0, t_end, times, M, Mf, C)."""
    from .system import check_system, rayleigh_damping

    check_system(system)
    if state is not None:
        check_state(state, integrator, int(system.n))
        t0 = float(state["t0"])
    t0, t_end, times = check_times(t0, t_end, output_times)
    M = sp.csr_matrix(system.mass(), dtype=float)
    return t0, t_end, times, M, mass_factor(system, M), rayleigh_damping(system, *rayleigh)


def check_state(state, integrator: str, n: int) -> None:
    for key in ("integrator", "t", "q", "v", "a"):
        if key not in state:
            raise InputError(f"the resume state lacks {key!r}; is it a checkpoint of this integrator?")
    if str(np.asarray(state["integrator"])) != integrator:
        raise InputError(
            f"the resume state was written by {str(np.asarray(state['integrator']))!r}, not {integrator!r}"
        )
    if np.asarray(state["q"]).shape != (n,):
        raise InputError(f"the resume state has {np.asarray(state['q']).shape} coordinates, the system {n}")


def strain_energy_at(system, q, t):
    """U(q) at time t as a callable, for :meth:`Energy.update`: evaluated when the balance is read, with
    the system's time set first where its constraints move (``set_time``)."""
    def U():
        set_time = getattr(system, "set_time", None)
        if set_time is not None:
            set_time(t)
        return system.strain_energy(q)
    return U


class _Deferred:
    """A float attribute that may be set to a callable returning it: the call is made (once) when the
    attribute is first read."""

    def __set_name__(self, owner, name):
        self.slot = "_" + name

    def __get__(self, obj, owner=None):
        if obj is None:
            return self
        value = obj.__dict__[self.slot]
        if callable(value):
            value = obj.__dict__[self.slot] = float(value())
        return value

    def __set__(self, obj, value):
        obj.__dict__[self.slot] = value if callable(value) else float(value)


class Energy:
    """Running energy balance ``T + U + D + E_num = T0 + U0 + W``.

    W and D are sums over the steps; T and U are functions of the state, so :meth:`update` may pass them
    as callables that are evaluated only when read (a checkpoint, the report): the strain energy is a
    kernel launch and the kinetic energy a product with M that most steps do not need.
    """

    T = _Deferred()
    U = _Deferred()

    def __init__(self, T0=0.0, U0=0.0, W=0.0, D=0.0, T=None, U=None):
        self.T0, self.U0, self.W, self.D = float(T0), float(U0), float(W), float(D)
        self.T = self.T0 if T is None else T
        self.U = self.U0 if U is None else U

    def update(self, T, U, dW, dD):
        """T and U (J, or callables returning them), the step's external work dW and dissipation dD."""
        self.T, self.U = T, U
        self.W += float(dW)
        self.D += float(dD)

    def as_state(self) -> dict:
        return dict(E_T0=self.T0, E_U0=self.U0, E_W=self.W, E_D=self.D, E_T=self.T, E_U=self.U)

    @classmethod
    def from_state(cls, s):
        return cls(float(s["E_T0"]), float(s["E_U0"]), float(s["E_W"]), float(s["E_D"]),
                   float(s["E_T"]), float(s["E_U"]))

    def report(self) -> dict:
        total0 = self.T0 + self.U0
        num = total0 + self.W - (self.T + self.U + self.D)
        return {
            "kinetic_energy": self.T,
            "strain_energy": self.U,
            "external_work": self.W,
            "damping_dissipation": self.D,
            "numerical_dissipation": num,
            "initial_energy": total0,
        }
