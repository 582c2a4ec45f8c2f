"""The blade at constant rotor speed, in the hub's (co-rotating) frame: steady state, modes, Campbell.

In the co-rotating frame every nodal vector turns with one rotation R(t) (positions about the axis
point o, gradients without offset), so with x the co-rotating full coordinates (docs/rotation.md)::

    M x'' + 2 M W x' + M W W (x - o_vec) = Q_k(x) + Q_e,     W = I (x) Omega a~   (each 3-vector)

M = m (x) I3 commutes with W, so the mass matrix stays constant, the Coriolis matrix G = 2 M W is skew
and the centrifugal force Q_c = -M W W (x - o_vec) = Omega^2 M P (x - o_vec) (P = I - a a^T) is linear
in x; its tangent -dQ_c/dx = -Omega^2 M P is the spin softening.

* :func:`steady_state`: Q_k(x) + Q_c(x) + Q_e = 0 by Newton with the speed squared (and the loads)
  stepped from zero, tangent K(x) - Omega^2 B^T M P B. Gravity acts in the inertial frame: in the
  co-rotating one it turns once per revolution, so it is left out of the steady state (a transient run
  has it).
* :func:`divergence_speed`: the linearised estimate of the speed at which the steady state stops
  existing, det(K0 + Omega^2 (K_sigma[u1] - M_P)) = 0 (u1 the linear centrifugal displacement at unit
  Omega^2, K_sigma[u1] the stress stiffness of its stresses, :func:`stress_stiffening`). The gate is the
  nonlinear path itself: :func:`steady_state` requires each step's equilibrium to have a positive
  definite tangent (docs/rotation.md, section 8).
* :func:`rotating_modes`: the quadratic eigenproblem (lam^2 M + lam (G + C) + K_eff) phi = 0 about the
  steady state, in state space; frequencies Im(lam) / 2 pi and damping ratios -Re(lam) / |lam|.
* :func:`campbell`: modes over a list of speeds, tracked from speed to speed by the MAC.
"""
from __future__ import annotations

import logging
import math

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import InputError, SolverError
from ..rotor import Rotor, check_rotor_constraints

log = logging.getLogger(__name__)


class CorotatingSystem:
    """The model in the hub's frame at speed omega (rad/s): the solvers' contract with the centrifugal
    force in the 'elastic' part (the effective potential U - Omega^2 / 2 (x - o)^T M P (x - o))."""

    def __init__(self, model, rotor: Rotor, omega: float | None = None, *, gravity: bool = False):
        check_rotor_constraints(model, transient=False)
        self.model, self.rotor = model, rotor
        self.n, self.q0 = model.n, model.q0
        self.o_vec = rotor.origin_vector(model.mesh.n_nodes)
        nb = model.n_dofs // 3
        self.MP = (model.M_full @ sp.kron(sp.identity(nb), sp.csr_matrix(rotor.P))).tocsr()
        self.MA = (model.M_full @ sp.kron(sp.identity(nb), sp.csr_matrix(rotor.A))).tocsr()
        self.Ks = (model.BT @ self.MP @ model.B).tocsr()  # spin softening per unit Omega^2
        self.G1 = (model.BT @ (2.0 * self.MA) @ model.B).tocsr()  # Coriolis per unit Omega (skew)
        self.Q_grav = np.zeros(model.n_dofs)
        lc = model.loads_config
        if not gravity and lc is not None and any(lc.gravity):
            from ..loads.gravity import gravity_force

            self.Q_grav = gravity_force(model.mesh, model.material.rho, model.material.thickness,
                                        lc.gravity, model.mass_gauss)
            log.warning("steady rotating state: gravity is left out (it turns once per revolution in "
                        "the hub's frame); a transient run with [rotor] has it")
        self.omega = rotor.omega if omega is None else float(omega)

    def centrifugal_full(self, x, omega=None) -> np.ndarray:
        w = self.omega if omega is None else omega
        return (w * w) * (self.MP @ (np.asarray(x) - self.o_vec))

    def mass(self):
        return self.model.mass()

    def elastic_force(self, q):
        x = self.model.expand(q)
        return self.model.BT @ (self.model.elastic_force_full(x) + self.centrifugal_full(x))

    def external_force(self, q, t=0.0):
        x = self.model.expand(q)
        return self.model.BT @ (self.model.external_force_full(x, t) - self.Q_grav)

    def stiffness(self, q):
        return (self.model.stiffness(q) - (self.omega ** 2) * self.Ks).tocsr()

    def strain_energy(self, q):
        d = self.model.expand(q) - self.o_vec
        return self.model.strain_energy(q) - 0.5 * self.omega ** 2 * float(d @ (self.MP @ d))

    def gyroscopic(self):
        return self.omega * self.G1


def _factor(K):
    from ..solvers.linalg import SPDFactor

    return SPDFactor(sp.csr_matrix(K))


def stress_stiffening(model, u_full: np.ndarray, size: float = 1e-3) -> sp.csr_matrix:
    """K_sigma[u] (n, n): the stress (geometric) stiffness of the stresses of the linear displacement
    u_full at the reference (docs/rotation.md, "No steady state").

    The tangent is K(q) = K_mat(q) + K_sigma(stress(q)); its plain directional derivative along u also
    holds dK_mat[u], the initial-displacement matrix (membrane-bending coupling proportional to the
    slopes of u, and each element's stiffness turned with it), indefinite and not small once the slopes
    exceed the thickness-to-length ratio: for a prebent blade, which the centrifugal load bends flapwise,
    it alone made K0 + Omega^2 (dK - M_P) singular at a fraction of the first natural frequency. Here
    the current coordinates stay at q0 and the *reference* moves to q0 -/+ e u: the strains at q0 are
    then +/- e eps[u] + O(e^2) while the strain gradients (current coordinates only) stay those of q0,
    so the central difference (K(ref q0 - e u) - K(ref q0 + e u)) / 2e is K_sigma[u], up to the O(strain)
    change of the reference metric and area. Plates and bonded junctions alike; e makes the largest
    moved coordinate ``size`` (m).
    """
    import dataclasses

    from ..element.junction import bonded_junction_term
    from ..element.thin_plate import ThinPlateKernels

    q0 = model.q0_full
    u_full = np.asarray(u_full, dtype=float)
    eps = size / max(float(np.max(np.abs(u_full))), 1e-300)
    K = []
    for sign in (1.0, -1.0):
        mesh = dataclasses.replace(model.mesh, nodes=(q0 - sign * eps * u_full).reshape(model.mesh.nodes.shape))
        kern = ThinPlateKernels(mesh, model.section, model.gauss)
        Ks = model._assembler.assemble(kern.element_tangents(q0, model.tangent_scheme))
        jt = getattr(model, "junction_term", None)
        if jt is not None:
            term = bonded_junction_term(mesh, model.section, jt.beta)
            term.set_stiffness(np.asarray(jt.k))
            Ks = Ks + model._term_assemblers[model.energy_terms.index(jt)].assemble(term.element_tangents(q0))
        K.append(Ks)
    return sp.csr_matrix((K[0] - K[1]) / (2.0 * eps))


def divergence_speed(system: CorotatingSystem) -> float:
    """Omega_div (rad/s): K0 + Omega^2 (dK[u1] - M_P) singular (module docstring); inf if none."""
    m = system.model
    K0 = m.stiffness(m.q0)
    F0 = _factor(K0)
    u1 = F0.solve(m.BT @ (system.MP @ (m.q0_full - system.o_vec)))  # linear centrifugal, Omega = 1
    dK = stress_stiffening(m, m.B @ u1)
    S = (system.Ks - dK).toarray()
    S = 0.5 * (S + S.T)
    # largest nu of S phi = nu K0 phi; Omega_div^2 = 1 / nu
    L = np.linalg.cholesky(K0.toarray())
    Li = sla.solve_triangular(L, np.eye(L.shape[0]), lower=True)
    nu = float(np.linalg.eigvalsh(Li @ S @ Li.T)[-1])
    return math.inf if nu <= 0.0 else 1.0 / math.sqrt(nu)


def _unstable(system, omega, w_lo, w_hi, why):
    w_div = divergence_speed(system)
    system.omega = omega
    return InputError(
        f"rotor speed = {omega:.6g} rad/s ({omega * 30 / math.pi:.6g} rpm) has no stable steady state: "
        f"{why} between {w_lo:.6g} and {w_hi:.6g} rad/s (spin softening or centrifugal compression beats "
        f"the stiffness and stress stiffening; the linearised estimate of the divergence speed, K0 + Omega^2 (K_sigma - M_P) "
        f"singular, is {w_div:.6g} rad/s); allowed range [0, {w_lo:.6g}] rad/s")


def steady_state(system: CorotatingSystem, *, steps: int = 5, max_iterations: int = 30,
                 tolerance: float = 1e-6, check_divergence: bool = True):
    """Equilibrium in the hub's frame at ``system.omega``. Returns (q (n,), info dict).

    The speed squared and the co-rotating loads are stepped together in ``steps`` equal increments;
    full Newton at each, convergence at |R| <= tolerance (|F_c| + |Q_e|). With ``check_divergence`` the
    tangent K(x_s) - Omega^2 M_P of each step's equilibrium must be positive definite (a stable state):
    otherwise an InputError names the speeds between which it was lost and :func:`divergence_speed`, the
    linearised estimate (which, from the reference alone, can fall below the speed at which the
    nonlinear path loses stability: docs/rotation.md). SolverError when Newton fails.
    """
    omega = system.omega
    info = {"omega_rad_s": omega, "steps": steps, "iterations": 0}
    w_stable = 0.0
    q = np.array(system.q0, dtype=float)
    x0 = system.model.expand(q)
    scale = np.linalg.norm(system.model.BT @ system.centrifugal_full(x0)) + np.linalg.norm(
        system.external_force(q)) + 1e-300
    # a Newton step below 1e-12 of the blade's size is round-off (the relative residual of a slow speed
    # stalls there, its centrifugal load being small against the elastic forces' rounding error)
    X = system.model.mesh.nodes[:, 0:3]
    step_floor = 1e-12 * float(np.max(X.max(axis=0) - X.min(axis=0)))
    for k in range(1, steps + 1):
        lam = k / steps
        system.omega = omega * math.sqrt(lam)
        for it in range(max_iterations):
            R = system.elastic_force(q) + lam * system.external_force(q)
            rn = float(np.linalg.norm(R)) / scale
            if rn <= tolerance:
                break
            Kt = system.stiffness(q)
            F = _factor(Kt)
            if not F.positive_definite:  # early iterations from q0: no prestress yet (lag modes)
                F = spla.splu(sp.csc_matrix(Kt))
            dq = F.solve(R)
            q = q + dq
            info["iterations"] += 1
            if float(np.max(np.abs(dq))) <= step_floor:  # at the round-off floor of the elastic force
                rn = float(np.linalg.norm(system.elastic_force(q) + lam * system.external_force(q))) / scale
                if rn <= 1e3 * tolerance:
                    break
        else:
            system.omega = omega
            raise SolverError(f"steady rotating state: Newton did not converge at "
                              f"{omega * math.sqrt(lam):.6g} rad/s (relative residual {rn:.3g})")
        if check_divergence:
            if not _factor(system.stiffness(q)).positive_definite:
                raise _unstable(system, omega, w_stable, system.omega,
                                "the tangent K(x_s) - Omega^2 M_P of the equilibrium turns indefinite")
            w_stable = system.omega
    system.omega = omega
    info["residual"] = rn
    info["positive_definite"] = bool(_factor(system.stiffness(q)).positive_definite)
    if not info["positive_definite"]:
        log.warning("steady rotating state at %.6g rad/s: the tangent is not positive definite "
                    "(an unstable state)", omega)
    return q, info


def _mac(a, b):
    num = np.abs(a.conj().T @ b) ** 2
    return num / np.outer(np.sum(np.abs(a) ** 2, axis=0), np.sum(np.abs(b) ** 2, axis=0))


def rotating_modes(system: CorotatingSystem, q, n_modes: int, *, C=None, dense_below: int = 1500):
    """The ``n_modes`` lowest modes of (lam^2 M + lam (G + C) + K_eff(q)) phi = 0.

    Returns (frequencies_hz (k,), damping_ratios (k,), shapes (n, k) complex, unit-normed). Dense
    state-space eigenproblem for n <= dense_below, else shift-invert Arnoldi about zero.
    """
    M = sp.csr_matrix(system.mass())
    K = sp.csr_matrix(system.stiffness(q))
    D = system.gyroscopic()
    if C is not None:
        D = D + C
    n = M.shape[0]
    k = int(n_modes)
    if not 1 <= k <= n:
        raise InputError(f"solver.n_modes = {k} is outside the allowed range [1, {n}]")
    if n <= dense_below:
        Md, Kd, Dd = M.toarray(), K.toarray(), sp.csr_matrix(D).toarray()
        Minv_K = sla.cho_solve(sla.cho_factor(Md), Kd)
        Minv_D = sla.cho_solve(sla.cho_factor(Md), Dd)
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv_K, -Minv_D]])
        lam, Z = sla.eig(A)
    else:
        I = sp.identity(n, format="csc")
        A = sp.bmat([[None, I], [-K, -D]], format="csc")
        Bm = sp.bmat([[I, None], [None, M]], format="csc")
        lu = spla.splu(A)  # shift 0: K_eff regular at a stable state
        op = spla.LinearOperator((2 * n, 2 * n), matvec=lambda z: lu.solve(Bm @ z), dtype=float)
        mu, Z = spla.eigs(op, k=min(2 * k + 4, 2 * n - 2), which="LM")
        lam = 1.0 / mu
    keep = lam.imag > 1e-9 * max(1.0, float(np.max(np.abs(lam))))
    lam, Z = lam[keep], Z[:, keep]
    order = np.argsort(np.abs(lam))[:k]
    lam, Z = lam[order], Z[:n, order]
    if lam.size < k:
        raise SolverError(f"rotating modes: only {lam.size} oscillating modes found of {k} asked "
                          "(an unstable or overdamped state?)")
    Z = Z / np.linalg.norm(Z, axis=0)
    freq = lam.imag / (2.0 * math.pi)
    zeta = -lam.real / np.abs(lam)
    return freq, zeta, Z


def campbell(model, rotor: Rotor, speeds_rad_s, n_modes: int, *, steps: int = 3, extra: int = 3):
    """Modes over speeds, tracked by the MAC. Returns dict with ``omega`` (n_s,), ``frequencies_hz``
    (n_s, k), ``damping`` (n_s, k), ``mac`` (n_s, k) (each tracked mode's MAC with its previous speed)."""
    speeds = np.asarray(speeds_rad_s, dtype=float)
    sysr = CorotatingSystem(model, rotor, 0.0)
    F, Z, Mac, Sh = [], [], [], None
    q = np.array(model.q0, dtype=float)
    nt = min(n_modes + extra, model.n)
    for w in speeds:
        sysr.omega = float(w)
        if w > 0:
            q, _ = steady_state(sysr, steps=steps)  # InputError where the state is unstable
        f, z, sh = rotating_modes(sysr, q, nt)
        if Sh is None:
            idx = np.arange(n_modes)
            mac = np.ones(n_modes)
        else:
            from scipy.optimize import linear_sum_assignment

            mm = _mac(Sh, sh)  # (n_modes tracked, nt)
            rows, cols = linear_sum_assignment(-mm)
            idx = cols[np.argsort(rows)]
            mac = mm[np.arange(n_modes), idx]
        F.append(f[idx])
        Z.append(z[idx])
        Mac.append(mac)
        Sh = sh[:, idx]
        log.info("campbell: %.4g rad/s: %s Hz", w, np.round(f[idx], 5).tolist())
    return {"omega": speeds, "rpm": speeds * 30.0 / math.pi, "frequencies_hz": np.array(F),
            "damping": np.array(Z), "mac": np.array(Mac)}


# -- what the verbs run --------------------------------------------------------------------------------------
def _setup(case, model):
    from .common import build_model

    timings = {}
    if model is None:
        model, timings = build_model(case)
    return model, Rotor(case.rotor), timings


def run_rotating_static(case, model=None) -> dict:
    """``ancf-blade static`` with a [rotor]: the steady state at the rotor speed (hub frame)."""
    from ..io.results import write_json, write_npz
    from .common import model_summary, output_dir

    model, rotor, timings = _setup(case, model)
    out = output_dir(case)
    system = CorotatingSystem(model, rotor)
    q, info = steady_state(system, steps=case.solver.load_steps, max_iterations=case.solver.max_iterations)
    x = model.expand(q)
    write_npz(out / "steady_state.npz", q=x, q_reference=model.q0_full, omega_rad_s=np.array(rotor.omega))
    if case.output.vtk:
        from ..io.vtk import write_surface_vtu

        write_surface_vtu(out / "deformed.vtu", model.mesh, x, subdivisions=case.output.vtk_subdivisions,
                          point_data={"displacement": x - model.q0_full})
    summary = {"analysis": "static", "case": case.name, "status": "ok", "rotor": rotor.describe(),
               "model": model_summary(model), "mass": float(model.total_mass),
               "tip_displacements": {n: model.displacement(n, x).tolist() for n in sorted(model.mesh.points)},
               "steady_state": info, "timings": timings, "output_dir": str(out)}
    write_json(out / "summary.json", summary)
    return summary


def run_rotating_modes(case, model=None) -> dict:
    """``ancf-blade modes`` with a [rotor]: modes about the steady state with the Coriolis matrix."""
    from ..io.results import write_json, write_npz
    from .common import model_summary, output_dir

    model, rotor, timings = _setup(case, model)
    out = output_dir(case)
    system = CorotatingSystem(model, rotor)
    q, info = (steady_state(system, steps=case.solver.load_steps) if rotor.omega > 0
               else (model.q0, {"omega_rad_s": 0.0}))
    f, zeta, Z = rotating_modes(system, q, case.solver.n_modes)
    shapes = np.stack([model.constraints.expand_rate(Z[:, i].real) for i in range(Z.shape[1])])
    write_npz(out / "modes.npz", frequencies_hz=f, damping_ratios=zeta, shapes_full=shapes,
              q_reference=model.expand(q))
    summary = {"analysis": "modes", "case": case.name, "status": "ok", "rotor": rotor.describe(),
               "model": model_summary(model), "mass": float(model.total_mass),
               "frequencies_hz": [float(v) for v in f], "damping_ratios": [float(v) for v in zeta],
               "tip_displacements": {}, "steady_state": info, "timings": timings, "output_dir": str(out)}
    write_json(out / "summary.json", summary)
    return summary


def parse_speeds(text: str) -> np.ndarray:
    """``"0:12:13"`` (start:stop:count, rpm) or ``"0,4,8"`` -> rpm values; InputError otherwise."""
    try:
        if ":" in text:
            a, b, n = text.split(":")
            n = int(n)
            if n < 1:
                raise ValueError
            return np.linspace(float(a), float(b), n)
        return np.array([float(v) for v in text.split(",") if v.strip()])
    except ValueError:
        raise InputError(f"--rpm {text!r} must be START:STOP:COUNT (e.g. 0:12:13) or comma-separated "
                         "speeds in rpm") from None


def run_campbell(case, rpm, model=None, *, harmonics=(1, 3, 6)) -> dict:
    """``ancf-blade campbell``: frequencies over rotor speeds (rpm), campbell.csv and campbell.png."""
    from ..io.results import write_csv, write_json
    from .common import model_summary, output_dir

    rpm = np.asarray(rpm, dtype=float)
    if rpm.size == 0 or np.any(rpm < 0) or not np.all(np.isfinite(rpm)):
        raise InputError(f"--rpm {rpm.tolist()}: speeds must be finite and >= 0")
    if case.rotor is None:
        from ..config import RotorConfig

        case = case.replace(rotor=RotorConfig(rpm=float(rpm.max())))
    model, rotor, timings = _setup(case, model)
    out = output_dir(case)
    k = case.solver.n_modes
    res = campbell(model, rotor, rpm * math.pi / 30.0, k)
    header = ["rpm", "omega_rad_s"] + [f"mode{i + 1}_hz" for i in range(k)] + [
        f"mode{i + 1}_damping" for i in range(k)] + [f"mode{i + 1}_mac" for i in range(k)]
    rows = [[float(r), float(w)] + list(map(float, f)) + list(map(float, z)) + list(map(float, m))
            for r, w, f, z, m in zip(rpm, res["omega"], res["frequencies_hz"], res["damping"], res["mac"])]
    write_csv(out / "campbell.csv", header, rows)
    if case.output.plots:
        from ..viz.campbell import plot_campbell

        plot_campbell(rpm, res["frequencies_hz"], out / "campbell.png", harmonics=harmonics,
                      title=f"{case.name}: Campbell diagram")
    summary = {"analysis": "campbell", "case": case.name, "status": "ok", "rotor": rotor.describe(),
               "model": model_summary(model), "mass": float(model.total_mass), "rpm": rpm.tolist(),
               "frequencies_hz": res["frequencies_hz"][-1].tolist(),
               "campbell_hz": res["frequencies_hz"].tolist(), "min_mac": float(res["mac"].min()),
               "tip_displacements": {}, "timings": timings, "output_dir": str(out)}
    write_json(out / "summary.json", summary)
    return summary
