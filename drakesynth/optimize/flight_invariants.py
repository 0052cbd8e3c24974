"""The flight's first integrals as knot constraints of the trajectory optimisation.

In flight the only external force is gravity, so the CoM follows the parabola of the take-off
and the central angular momentum is constant:

    p_WCm(q_k) = p0 + v0 t_k + g t_k^2 / 2,   v_WCm(q_k, v_k) = v0 + g t_k,   H(q_k, v_k) = H0,
    t_k = k T / (N - 1)

(x and z of the CoM, the pitch component of H about the CoM; 5 rows per knot). These are exact
consequences of the base rows of the equations of motion. Hermite-Simpson collocation of the
base rows only meets them to its truncation error, and an optimiser with large torques exploits
that error: on a one-rotation flight of 15 knots the base rows held to 1e-12 at every knot and
midpoint while the CoM ended 0.17 m off its parabola (measured). The transcription therefore
replaces the midpoint base rows (x, z kinematic; x, z, pitch dynamic: 5 per interval) by these
5 rows at the interval's end knot; the knot base rows (a_WCm = g, dH/dt = 0) stay.
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable

from drakesynth.optimize.flight_transcription import cubic_midpoint, float_values, with_gradient

P_SCALE, V_SCALE, H_SCALE = 0.1, 1.0, 10.0  # m, m/s, kg m^2/s per scaled row
_XZ = [0, 2]


def centroidal(plant, ctx, q, v) -> np.ndarray:
    """[p_WCm x, z, v_WCm x, z, H_y about the CoM] of the plant at (q, v)."""
    plant.SetPositions(ctx, q)
    plant.SetVelocities(ctx, v)
    p = plant.CalcCenterOfMassPositionInWorld(ctx)
    v_WCm = plant.CalcCenterOfMassTranslationalVelocityInWorld(ctx)
    H = plant.CalcSpatialMomentumInWorldAboutPoint(ctx, p).rotational()[1]
    return np.r_[p[_XZ], v_WCm[_XZ], H]


def centroidal_jacobian(plant, ctx, q, v, eps_q=1e-5) -> tuple[np.ndarray, np.ndarray]:
    """``centroidal`` (5,) and its Jacobian (5, nq + nv) wrt [q, v]: central differences in q
    (values exact), exact in v (the CoM velocity's Jacobian; H is linear in v)."""
    nq, nv = len(q), len(v)
    c = centroidal(plant, ctx, q, v)
    J = np.zeros((5, nq + nv))
    for i in range(nq):
        e = np.zeros(nq)
        e[i] = eps_q
        plus, minus = centroidal(plant, ctx, q + e, v), centroidal(plant, ctx, q - e, v)
        J[:, i] = (plus - minus) / (2 * eps_q)
    plant.SetPositions(ctx, q)
    W = plant.world_frame()
    J[2:4, nq:] = plant.CalcJacobianCenterOfMassTranslationalVelocity(
        ctx, JacobianWrtVariable.kV, W, W
    )[_XZ]
    for i in range(nv):
        e = np.zeros(nv)
        e[i] = 1.0
        J[4, nq + i] = centroidal(plant, ctx, q, e)[4]
    return c, J


class KnotInvariants:
    """Constraint function on [q_k, v_k, T]: the rows of the module doc, scaled, at knot k of
    ``intervals``; the reference (p0, v0, H0) is the take-off state x0 (nq + nv)."""

    EPS_Q = 1e-5

    def __init__(self, plant, x0, knot: int, intervals: int):
        self.plant, self.ctx = plant, plant.CreateDefaultContext()
        self.nq, self.nv = plant.num_positions(), plant.num_velocities()
        self.ref = centroidal(plant, self.ctx, x0[: self.nq], x0[self.nq :])
        self.g = plant.gravity_field().gravity_vector()[_XZ]
        self.frac = knot / intervals
        self.scale = np.array([P_SCALE, P_SCALE, V_SCALE, V_SCALE, H_SCALE])

    def residual(self, q, v, T) -> np.ndarray:
        t = self.frac * T
        p0, v0, H0 = self.ref[:2], self.ref[2:4], self.ref[4]
        target = np.r_[p0 + v0 * t + 0.5 * self.g * t**2, v0 + self.g * t, H0]
        return (centroidal(self.plant, self.ctx, q, v) - target) / self.scale

    def __call__(self, z):
        zv = float_values(z)
        nq, nv = self.nq, self.nv
        return with_gradient(z, *self.evaluate(zv[:nq], zv[nq : nq + nv], zv[-1]))

    def evaluate(self, q, v, T) -> tuple[np.ndarray, np.ndarray]:
        """The scaled residual (5,) and its Jacobian (5, nq + nv + 1) wrt [q, v, T]."""
        nq, nv = self.nq, self.nv
        r = self.residual(q, v, T)
        J = np.zeros((5, nq + nv + 1))
        for i in range(nq):  # central differences in q (values exact)
            e = np.zeros(nq)
            e[i] = self.EPS_Q
            J[:, i] = (self.residual(q + e, v, T) - self.residual(q - e, v, T)) / (2 * self.EPS_Q)
        plant, ctx = self.plant, self.ctx
        plant.SetPositions(ctx, q)
        W = plant.world_frame()
        J_cm = plant.CalcJacobianCenterOfMassTranslationalVelocity(
            ctx, JacobianWrtVariable.kV, W, W
        )[_XZ]
        J[2:4, nq : nq + nv] = J_cm / V_SCALE
        for i in range(nv):  # H is linear in v: unit rates give its row exactly
            e = np.zeros(nv)
            e[i] = 1.0
            J[4, nq + i] = centroidal(plant, ctx, q, e)[4] / H_SCALE
        t = self.frac * T
        v0 = self.ref[2:4]
        J[0:2, -1] = -(v0 + self.g * t) * self.frac / P_SCALE
        J[2:4, -1] = -self.g * self.frac / V_SCALE
        return r, J


class MidpointInvariants:
    """Constraint function on [q0, v0, a0, q1, v1, a1, T] of interval k: the rows of the module
    doc at its Hermite-Simpson midpoint, q_c = (q0 + q1) / 2 + h / 8 (v0 - v1), v_c = (v0 + v1)
    / 2 + h / 8 (a0 - a1), t_c = (k + 1/2) h, h = T / intervals (the transcription's cubics,
    drakesynth.optimize.flight_transcription). Without them the midpoint's base acceleration is
    free, and an optimiser can balance a hinge's midpoint dynamics on it: a 2.25 x flight
    reversed the knee by 18 rad/s in one 15 ms interval with its knots' accelerations of the
    opposite sign, which the synthesis flew at 8.3 x (measured)."""

    def __init__(self, plant, x0, interval: int, intervals: int):
        self.knot = KnotInvariants(plant, x0, 2 * interval + 1, 2 * intervals)
        self.nq, self.nv, self.n = self.knot.nq, self.knot.nv, intervals

    def __call__(self, z):
        zv = float_values(z)
        nq, nv = self.nq, self.nv
        q0, v0, a0, q1, v1, a1 = np.split(zv[:-1], np.cumsum([nq, nv, nv, nq, nv]))
        T = zv[-1]
        c = T / (8 * self.n)
        q_c, v_c = cubic_midpoint(q0, v0, q1, v1, 8 * c), cubic_midpoint(v0, a0, v1, a1, 8 * c)
        r, J_c = self.knot.evaluate(q_c, v_c, T)  # (5,), (5, nq + nv + 1)
        Jq, Jv, JT = J_c[:, :nq], J_c[:, nq : nq + nv], J_c[:, -1]
        JT = JT + (Jq @ (v0 - v1) + Jv @ (a0 - a1)) / (8 * self.n)  # through h = T / n
        J = np.hstack([0.5 * Jq, c * Jq + 0.5 * Jv, c * Jv, 0.5 * Jq, -c * Jq + 0.5 * Jv,
                       -c * Jv, JT[:, None]])  # fmt: skip
        return with_gradient(z, r, J)
