"""The rotor: a blade turning about a hub axis (the ``[rotor]`` case section; docs/rotation.md).

Three pieces, each pure numpy:

* :class:`SpeedLaw` - the hub angle theta(t), speed Omega(t) and acceleration: constant, or Kane, Ryan and
  Banerjee's (1987) spin-up Omega(t) = Omega_s / T_s (t - T_s / (2 pi) sin(2 pi t / T_s)) up to T_s, then
  Omega_s.
* :class:`Rotor` - the axis a (unit) through the point o, the placement of the blade on the hub (pitch
  about its span, cone towards +a, the root at ``hub_radius`` from the axis, the initial azimuth) and the
  rigid rotation of a full nodal-coordinate vector: positions about o, gradient vectors without offset,
  ``x -> o_vec + R (x - o_vec)`` with o_vec holding o in every position slot and zero in every gradient
  slot.
* :class:`PrescribedRotation` - the transient system in inertial absolute coordinates with the root
  following the hub (a rheonomic constraint)::

      q_full = B q + q_p(t),   q_p(t) = o_vec + R(t) (q_fixed - o_vec)   (held rows only)
      M_red q'' = B^T (Q_k(q_full) + Q_e(q_full, t) - M_full q_p''(t))

  The mass matrix stays B^T M B: constant. It offers the solvers' narrow contract
  (solvers/system.py) plus the optional ``set_time(t)``: the solvers tell it the time before they
  evaluate forces, the tangent or the strain energy (the clamped coordinates, on which the elastic
  force depends, move with t). The solvers never import this module.

The energy of the whole blade (free and prescribed coordinates) obeys
``d(T + U)/dt = v_full . Q_e + q_p' . lambda`` with the clamp reaction
``lambda = M_full a_full - Q_k - Q_e`` (B^T lambda = 0 by the equations of motion): the work of the
prescribed motion, :meth:`PrescribedRotation.power`.
"""
from __future__ import annotations

import dataclasses
import logging
import math

import numpy as np

from .errors import InputError

log = logging.getLogger(__name__)


def skew(a) -> np.ndarray:
    """(3, 3) matrix of the cross product a x ."""
    a = np.asarray(a, dtype=float)
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def rotation(axis, angle: float) -> np.ndarray:
    """(3, 3) rotation by ``angle`` (rad) about the unit vector ``axis`` (Rodrigues)."""
    A = skew(axis)
    return np.eye(3) + math.sin(angle) * A + (1.0 - math.cos(angle)) * (A @ A)


class SpeedLaw:
    """Hub angle (rad), speed (rad/s) and angular acceleration (rad/s^2) against time (s).

    ``omega``: the constant (or final) speed; ``spin_up``: T_s (None: constant speed from t = 0).
    """

    def __init__(self, omega: float, spin_up: float | None = None):
        self.omega_s = float(omega)
        self.T_s = None if spin_up is None else float(spin_up)

    def angle(self, t: float) -> float:
        W, T = self.omega_s, self.T_s
        if T is None:
            return W * t
        if t < T:
            c = T / (2.0 * math.pi)
            return W / T * (0.5 * t * t + c * c * (math.cos(2.0 * math.pi * t / T) - 1.0))
        return 0.5 * W * T + W * (t - T)

    def speed(self, t: float) -> float:
        W, T = self.omega_s, self.T_s
        if T is None or t >= T:
            return W
        return W / T * (t - T / (2.0 * math.pi) * math.sin(2.0 * math.pi * t / T))

    def acceleration(self, t: float) -> float:
        W, T = self.omega_s, self.T_s
        if T is None or t >= T:
            return 0.0
        return W / T * (1.0 - math.cos(2.0 * math.pi * t / T))


class Rotor:
    """Axis, placement and speed law of a ``[rotor]`` section (RotorConfig)."""

    def __init__(self, cfg):
        self.cfg = cfg
        a = np.asarray(cfg.axis, dtype=float)
        self.axis = a / np.linalg.norm(a)
        self.origin = np.asarray(cfg.origin, dtype=float)
        self.A = skew(self.axis)  # a x
        self.P = np.eye(3) - np.outer(self.axis, self.axis)  # projection on the rotor plane, = -A A
        self.omega = cfg.omega_rad_s
        self.law = SpeedLaw(self.omega, cfg.spin_up)

    @classmethod
    def from_config(cls, cfg):
        return None if cfg is None else cls(cfg)

    # -- nodal vectors ---------------------------------------------------------------------------------
    def origin_vector(self, n_nodes: int) -> np.ndarray:
        """(9 n_nodes,) o in every position slot, zero in the gradient slots."""
        o = np.zeros((n_nodes, 3, 3))
        o[:, 0, :] = self.origin
        return o.reshape(-1)

    @staticmethod
    def apply(T: np.ndarray, x: np.ndarray) -> np.ndarray:
        """The 3x3 matrix T applied to every 3-vector of the full vector x (positions and gradients)."""
        return (np.asarray(x, dtype=float).reshape(-1, 3) @ T.T).reshape(-1)

    def rotate(self, x: np.ndarray, angle: float) -> np.ndarray:
        """Rigid rotation of a full coordinate vector about the axis: o_vec + R (x - o_vec)."""
        o = self.origin_vector(x.size // 9)
        return o + self.apply(rotation(self.axis, angle), x - o)

    # -- placement on the hub --------------------------------------------------------------------------
    def place(self, mesh):
        """The mesh moved rigidly onto the hub: pitch, cone, hub radius, azimuth (class docstring).

        The root point p is the centroid of the clamped nodes, the span direction e_s points from p to
        the named point ``tip_mid``; e_r is e_s projected on the rotor plane. Pitch turns the blade about
        e_s through p, cone about e_r x a (e_r towards +a); then p goes to o + ((p - o) . a) a +
        hub_radius e_r and the whole turns by the azimuth about the axis.
        """
        clamped = np.asarray(mesh.clamped, dtype=np.int64)
        if clamped.size == 0:
            raise InputError("[rotor] needs a clamped root (geometry.clamp = 'none' leaves the blade free)")
        if "tip_mid" not in mesh.points:
            raise InputError("[rotor] needs the named point 'tip_mid' to find the span direction")
        from .loads.concentrated import point_shape

        X = mesh.nodes
        p = X[clamped, 0:3].mean(axis=0)
        N, dofs = point_shape(mesh, "tip_mid")
        tip = N @ X.reshape(-1)[dofs].reshape(12, 3)
        e_s = tip - p
        e_s /= np.linalg.norm(e_s)
        e_r = self.P @ e_s
        if np.linalg.norm(e_r) < 1e-6:
            raise InputError(f"rotor.axis = {list(self.cfg.axis)} is parallel to the blade's span "
                             f"{np.round(e_s, 6).tolist()}; the axis must cross the span")
        e_r /= np.linalg.norm(e_r)
        n_cone = np.cross(e_r, self.axis)
        R = (rotation(self.axis, math.radians(self.cfg.azimuth_deg))
             @ rotation(n_cone, math.radians(self.cfg.cone_deg))
             @ rotation(e_s, math.radians(self.cfg.pitch_deg)))
        R_az = rotation(self.axis, math.radians(self.cfg.azimuth_deg))
        p_new = self.origin + R_az @ (((p - self.origin) @ self.axis) * self.axis + self.cfg.hub_radius * e_r)
        nodes = X.reshape(-1, 3, 3) @ R.T
        nodes[:, 0, :] += p_new - R @ p
        log.info("rotor: root point %s placed at %s (hub radius %g m)", p, p_new, self.cfg.hub_radius)
        return dataclasses.replace(mesh, nodes=nodes.reshape(-1, 9))

    def describe(self) -> dict:
        return {"axis": self.axis.tolist(), "origin": self.origin.tolist(), "omega_rad_s": self.omega,
                "rpm": self.omega * 60.0 / (2.0 * math.pi), "spin_up_s": self.law.T_s,
                "hub_radius": self.cfg.hub_radius, "cone_deg": self.cfg.cone_deg,
                "pitch_deg": self.cfg.pitch_deg, "azimuth_deg": self.cfg.azimuth_deg}


def check_rotor_case(case) -> None:
    """InputError, before anything is built, for the constraints a [rotor] transient cannot turn with the
    hub (:func:`check_rotor_constraints`)."""
    from .config import root_clamp_of

    g = case.geometry
    clamp = root_clamp_of(case)  # a rotor case that leaves the key out gets "full"
    if clamp != "full":
        raise InputError(f"geometry.root_clamp = {clamp!r} with a [rotor] transient: use 'full' (steady "
                         "state, modes and campbell take both); the rotation clamp's condition n . r_y = 0 "
                         "would have to turn with the hub, which makes the mass matrix B^T M B "
                         "time-dependent")
    if g.reduced_order:
        raise InputError("geometry.reduced_order = true with a [rotor] transient: use false (steady state, "
                         "modes and campbell take it); it holds single gradient components, which cannot "
                         "turn with the hub")


def check_rotor_constraints(model, transient: bool = True) -> np.ndarray:
    """(n_dofs,) bool mask of the held rows; InputError where the constraints do not turn with the hub.

    In the hub's frame (steady state, modes) the constraints are constant, so any clamp works. For the
    transient the held rows must be whole 3-vectors (positions or gradients; the reduced-order model and
    the simply supported plate hold single components) and in inertial coordinates no row of B may mix
    coordinates (the rotation clamp holds a normal slope n . r_y = 0 with n fixed in space; turning it with
    the hub, B(t) = R(t) B0 on those rows only, would make B^T M B time-dependent). Ties (skin junctions)
    copy whole 3-vectors with one factor, which commutes with the rotation.
    """
    B = model.B.tocsr()
    held = np.diff(B.indptr) == 0
    whole = held.reshape(-1, 3)
    mixed = B.nnz and np.any(np.diff(B.indptr) > 1)
    if transient and (mixed or np.any(whole.any(axis=1) != whole.all(axis=1))):
        raise InputError("a [rotor] transient needs constraints that turn with the hub: whole nodal vectors "
                         "held (root_clamp = 'full', reduced_order = false, no simply supported edge); this "
                         "model's constraints mix or hold single components, fixed in space")
    return held


class PrescribedRotation:
    """The transient system of a model whose root follows the hub (module docstring).

    Parameters
    ----------
    model : Model
        Built on the placed mesh (:meth:`Rotor.place`); its ``q_fixed`` are the root's coordinates at
        t = 0.
    rotor : Rotor

    Attributes
    ----------
    n, q0 : the solvers' contract (q0: the placed reference, the hub at its initial azimuth)
    v0 : (n,) initial free velocities: the rigid rotation at Omega(0) (zero for a spin-up)
    """

    def __init__(self, model, rotor: Rotor):
        self.model, self.rotor = model, rotor
        self.held = check_rotor_constraints(model)
        self.n = model.n
        self.q0 = model.q0
        self.o_vec = rotor.origin_vector(model.mesh.n_nodes)
        self.rel_fixed = np.where(self.held, model.constraints.q_fixed - self.o_vec, 0.0)
        self.t = None
        self.set_time(0.0)
        v_full = rotor.law.speed(0.0) * rotor.apply(rotor.A, model.q0_full - self.o_vec)
        self.v0 = model.constraints.restrict(v_full + model.constraints.q_fixed)

    # -- prescribed motion -----------------------------------------------------------------------------
    def set_time(self, t: float) -> None:
        """Evaluate q_p, q_p' and q_p'' at time t (s); the solvers call this before each evaluation."""
        t = float(t)
        if t == self.t:
            return
        r, law = self.rotor, self.rotor.law
        th, w, al = law.angle(t), law.speed(t), law.acceleration(t)
        rel = r.apply(rotation(r.axis, th), self.rel_fixed)  # R (q_fixed - o), held rows
        self.t = t
        self.q_p = np.where(self.held, self.o_vec + rel, 0.0)
        self.v_p = w * r.apply(r.A, rel)
        self.a_p = r.apply(al * r.A + w * w * (r.A @ r.A), rel)
        self._inertia_red = self.model.BT @ (self.model.M_full @ self.a_p)

    def full(self, q: np.ndarray, t: float | None = None) -> np.ndarray:
        """(n_dofs,) inertial full coordinates B q + q_p(t)."""
        if t is not None:
            self.set_time(t)
        return self.model.B @ np.asarray(q, dtype=float) + self.q_p

    def full_rate(self, v: np.ndarray, t: float | None = None) -> np.ndarray:
        """(n_dofs,) full velocities B v + q_p'(t)."""
        if t is not None:
            self.set_time(t)
        return self.model.B @ np.asarray(v, dtype=float) + self.v_p

    def to_rotating(self, q_full: np.ndarray, t: float) -> np.ndarray:
        """Full coordinates seen in the hub's frame: o_vec + R(t)^T (q_full - o_vec)."""
        return self.rotor.rotate(np.asarray(q_full, dtype=float), -self.rotor.law.angle(t))

    # -- the solvers' contract -------------------------------------------------------------------------
    def mass(self):
        return self.model.mass()

    def elastic_force(self, q):
        return self.model.BT @ self.model.elastic_force_full(self.full(q))

    def external_force(self, q, t: float = 0.0):
        self.set_time(t)
        return self.model.BT @ self.model.external_force_full(self.full(q), t) - self._inertia_red

    def stiffness(self, q):
        return self.model.stiffness(self.full(q))

    def strain_energy(self, q) -> float:
        return self.model.strain_energy(self.full(q))

    # -- energy ----------------------------------------------------------------------------------------
    def energies(self, t, q, v, a) -> dict:
        """The whole blade's energy terms at (t, q, v, a): kinetic and strain energy (J), the potential
        of the constant loads (gravity, point and edge loads; J, zero at the reference), and the power (W)
        of the prescribed motion and of the other (state- or time-dependent) loads. Module docstring;
        :func:`energy_balance` sums them over time."""
        m = self.model
        x = self.full(q, t)
        v_full = self.full_rate(v)
        a_full = m.B @ np.asarray(a, dtype=float) + self.a_p
        Qk = m.elastic_force_full(x)
        Qe = m.external_force_full(x, t)
        lam = m.M_full @ a_full - Qk - Qe  # the clamp reaction on the held rows (zero power elsewhere)
        return {"kinetic": 0.5 * float(v_full @ (m.M_full @ v_full)), "strain": m.strain_energy(x),
                "potential": -float(m.Q_const @ (x - m.q0_full)),
                "power_prescribed": float(self.v_p @ lam), "power_loads": float(v_full @ (Qe - m.Q_const))}


#: the columns of the per-output energy record of a rotor transient (PrescribedRotation.energies)
ENERGY_TERMS = ("kinetic", "strain", "potential", "power_prescribed", "power_loads")


def energy_balance(t, rows) -> dict:
    """The energy balance of a rotor transient from the terms at its output times.

    ``rows``: (n_t, 5) in the order of :data:`ENERGY_TERMS`. The works are trapezoidal sums of the powers
    over the outputs (so their error is of order dt_output^2: the outputs must resolve the spin-up); the
    remainder E_0 + W_prescribed + W_loads - (T + U + V) is the numerical dissipation of the integrator
    plus that quadrature error.
    """
    t = np.asarray(t, dtype=float)
    r = np.asarray(rows, dtype=float).reshape(len(t), len(ENERGY_TERMS))
    if len(t) == 0:
        return {}
    dt = np.diff(t)
    W_p = float(np.sum(0.5 * dt * (r[1:, 3] + r[:-1, 3])))
    W_l = float(np.sum(0.5 * dt * (r[1:, 4] + r[:-1, 4])))
    E0 = float(r[0, 0] + r[0, 1] + r[0, 2])
    E = float(r[-1, 0] + r[-1, 1] + r[-1, 2])
    num = E0 + W_p + W_l - E
    scale = max(abs(E0) + abs(W_p) + abs(W_l), abs(E), 1e-300)
    return {"basis": "whole blade, inertial frame (free and prescribed coordinates)",
            "kinetic_energy": float(r[-1, 0]), "strain_energy": float(r[-1, 1]),
            "potential_energy": float(r[-1, 2]), "prescribed_motion_work": W_p, "external_work": W_l,
            "initial_energy": E0, "numerical_dissipation": num, "relative_imbalance": abs(num) / scale}
