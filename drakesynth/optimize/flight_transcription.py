"""Implicit Hermite-Simpson collocation of a MultibodyPlant on a MathematicalProgram.

Decision variables per knot k: q_k, v_k, vdot_k (a_k), actuation u_k (and a grip force
lambda_k where a closed-loop point constraint holds); one free final time T with equal intervals
h = T / (N - 1). Constraints, written with the plant's inverse dynamics (RNEA, no mass-matrix
inverse; derivatives see InverseDynamics):

    knots:     ID(q_k, v_k, a_k) = B u_k + G(q_k)^T lambda_k,     ID = M a + C v - tau_g
    midpoints: the cubic Hermite of q through (q0, v0, q1, v1) and of v through (v0, a0, v1, a1)
               gives q_c, v_c and their derivatives qd_c, a_c at t + h/2:
               qd_c = v_c,   ID(q_c, v_c, a_c) = B (u0 + u1)/2 + G(q_c)^T lambda_c

This is Drake's DirectCollocation scheme (same cubic, same first-order-hold input) in implicit
form; the base rows of ID carry no B column, so the base receives no generalized force. G is the
Jacobian (x, z rows) of p_WA - p_WB of a relative point pair (the grip). The flight
optimisation keeps only some midpoint rows (``SegmentCollocation(rows=...)``): those of the
unactuated base are replaced by the flight's first integrals at the knots
(drakesynth.optimize.flight_invariants).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff
from pydrake.multibody.tree import JacobianWrtVariable, MultibodyForces

_ROWS = [0, 2]  # world x, z


@dataclass
class PointPair:
    """Point A on body_a coincident with point B on body_b (planar: world x and z rows)."""

    body_a: str
    p_AQ: np.ndarray
    body_b: str
    p_BQ: np.ndarray


class InverseDynamics:
    """r(q, v, a, lambda) = M a + C v - tau_g - G^T lambda and its Jacobian.

    Derivatives in double precision (AutoDiff of the plant's inverse dynamics measured 5-8 ms per
    call here, this about 2 ms): dr/da = M(q); dr/dv by central differences of C v with unit
    steps, exact because C v is quadratic in v; dr/dq by forward differences (step 1e-7, error
    about 1e-6 relative: SNOPT needs Jacobians, not exact ones; the values are exact)."""

    EPS_Q = 1e-5

    def __init__(self, plant, pair: PointPair | None = None):
        self.plant = plant
        self.ctx = plant.CreateDefaultContext()
        self.forces = MultibodyForces(plant)
        self.nq, self.nv = plant.num_positions(), plant.num_velocities()
        self.B = plant.MakeActuationMatrix()
        self.pair = pair
        if pair is not None:
            self.frames = [
                plant.GetBodyByName(pair.body_a).body_frame(),
                plant.GetBodyByName(pair.body_b).body_frame(),
            ]
            self.points = [
                np.asarray(pair.p_AQ, float).reshape(3, 1),
                np.asarray(pair.p_BQ, float).reshape(3, 1),
            ]

    def _grip(self):
        """(G, gap): Jacobian (2, nv) and value (2,) of (p_WA - p_WB)[x, z] at the context."""
        W = self.plant.world_frame()
        J, gap = np.zeros((2, self.nv)), np.zeros(2)
        for sign, frame, p in zip((1.0, -1.0), self.frames, self.points, strict=True):
            J += (
                sign
                * self.plant.CalcJacobianTranslationalVelocity(
                    self.ctx, JacobianWrtVariable.kV, frame, p, W, W
                )[_ROWS]
            )
            gap += sign * self.plant.CalcPointsPositions(self.ctx, frame, p, W)[_ROWS, 0]
        return J, gap

    def residual(self, q, v, a, lam=None) -> np.ndarray:
        """r in double precision."""
        plant, ctx = self.plant, self.ctx
        plant.SetPositions(ctx, q)
        plant.SetVelocities(ctx, v)
        plant.CalcForceElementsContribution(ctx, self.forces)
        r = plant.CalcInverseDynamics(ctx, a, self.forces)
        if lam is not None:
            r = r - self._grip()[0].T @ lam
        return r

    def evaluate(self, q, v, a, lam=None):
        """(r, dr/d[q, v, a], dr/dlambda, gap, dgap/dq); grip terms None without lambda."""
        plant, ctx, nq, nv = self.plant, self.ctx, self.nq, self.nv
        r = self.residual(q, v, a, lam)
        M = plant.CalcMassMatrix(ctx)  # the context holds q from residual()
        Jq, Jv = np.empty((nv, nq)), np.empty((nv, nv))
        for i in range(nv):
            e = np.zeros(nv)
            e[i] = 1.0
            plant.SetVelocities(ctx, v + e)
            b_plus = plant.CalcBiasTerm(ctx)
            plant.SetVelocities(ctx, v - e)
            Jv[:, i] = 0.5 * (b_plus - plant.CalcBiasTerm(ctx))
        for i in range(nq):
            e = np.zeros(nq)
            e[i] = self.EPS_Q
            Jq[:, i] = (self.residual(q + e, v, a, lam) - self.residual(q - e, v, a, lam)) / (
                2 * self.EPS_Q
            )
        J = np.hstack([Jq, Jv, M])
        if self.pair is None or lam is None:
            return r, J, None, None, None
        plant.SetPositions(ctx, q)
        G, gap = self._grip()
        return r, J, -G.T, gap, G

    def gap(self, q):
        """(gap, dgap/dq) of the point pair at q (q-dot = v, so dgap/dq = G)."""
        self.plant.SetPositions(self.ctx, q)
        G, gap = self._grip()
        return gap, G


def with_gradient(z, value, jac):
    """value (floats) for float input, else AutoDiff carrying jac @ dz."""
    if z.dtype != object:
        return value
    dz = ExtractGradient(z)
    return InitializeAutoDiff(value, jac @ dz)[:, 0]


def cubic_midpoint(x0, xd0, x1, xd1, h):
    """The cubic Hermite through (x0, xd0) and (x1, xd1), h apart, at its midpoint: the
    transcription's q_c (from q and v) and v_c (from v and a)."""
    return 0.5 * (x0 + x1) + h / 8 * (xd0 - xd1)


def float_values(z):
    return ExtractValue(z)[:, 0] if z.dtype == object else np.asarray(z, float)


class KnotDynamics:
    """Constraint function on [q, v, a, u, (lambda)]: (ID - B u - G^T lambda) / tau_scale = 0."""

    def __init__(self, dyn: InverseDynamics, tau_scale: float, grip: bool):
        self.dyn, self.s, self.grip = dyn, tau_scale, grip
        self.nu = dyn.B.shape[1]

    def __call__(self, z):
        zv = float_values(z)
        nq, nv, nu = self.dyn.nq, self.dyn.nv, self.nu
        q, v, a = zv[:nq], zv[nq : nq + nv], zv[nq + nv : nq + 2 * nv]
        u = zv[nq + 2 * nv : nq + 2 * nv + nu]
        lam = zv[nq + 2 * nv + nu :] if self.grip else None
        r, J, Jl, _, _ = self.dyn.evaluate(q, v, a, lam)
        parts = [J, -self.dyn.B] + ([Jl] if self.grip else [])
        return with_gradient(z, (r - self.dyn.B @ u) / self.s, np.hstack(parts) / self.s)


class SegmentCollocation:
    """Constraint function on [q0, v0, a0, u0, q1, v1, a1, u1, T, (lambda_c)] (module doc):
    kinematic rows (qd_c - v_c) / v_scale, dynamic rows (ID_c - B u_c - G^T lambda_c) / tau_s;
    ``rows`` selects which of the nq + nv rows are returned (all by default)."""

    def __init__(
        self, dyn: InverseDynamics, intervals: int, tau_scale, v_scale, grip: bool, rows=None
    ):
        self.dyn, self.n, self.s, self.sv, self.grip = dyn, intervals, tau_scale, v_scale, grip
        self.nu = dyn.B.shape[1]
        self.rows = np.arange(dyn.nq + dyn.nv) if rows is None else np.asarray(rows)

    def midpoint(self, zv):
        """q_c, v_c, qd_c, a_c, u_c and d[q_c, v_c, a_c]/dz, d(qd_c - v_c)/dz (floats)."""
        nq, nv, nu = self.dyn.nq, self.dyn.nv, self.nu
        w = nq + 2 * nv + nu
        x0, x1 = zv[:w], zv[w : 2 * w]
        T = zv[2 * w]
        h = T / self.n
        q0, v0, a0, u0 = np.split(x0, [nq, nq + nv, nq + 2 * nv])
        q1, v1, a1, u1 = np.split(x1, [nq, nq + nv, nq + 2 * nv])
        q_c, v_c = cubic_midpoint(q0, v0, q1, v1, h), cubic_midpoint(v0, a0, v1, a1, h)
        qd_c = -1.5 * (q0 - q1) / h - 0.25 * (v0 + v1)
        a_c = -1.5 * (v0 - v1) / h - 0.25 * (a0 + a1)
        u_c = 0.5 * (u0 + u1)
        Iq, Iv = np.eye(nq), np.eye(nv)
        dh = 1.0 / self.n
        D = np.zeros((nq + 2 * nv, 2 * w + 1))  # d[q_c, v_c, a_c]/d[x0, x1, T]
        K = np.zeros((nq, 2 * w + 1))  # d(qd_c - v_c)/d[x0, x1, T]  (nq = nv here)
        for side, sgn in ((0, 1.0), (w, -1.0)):
            D[:nq, side : side + nq] = 0.5 * Iq
            D[:nq, side + nq : side + nq + nv] = sgn * h / 8 * Iv
            D[nq : nq + nv, side + nq : side + nq + nv] = 0.5 * Iv
            D[nq : nq + nv, side + nq + nv : side + nq + 2 * nv] = sgn * h / 8 * Iv
            D[nq + nv :, side + nq : side + nq + nv] = -sgn * 1.5 / h * Iv
            D[nq + nv :, side + nq + nv : side + nq + 2 * nv] = -0.25 * Iv
            K[:, side : side + nq] = -sgn * 1.5 / h * Iq
            K[:, side + nq : side + nq + nv] = -0.25 * Iv - 0.5 * Iv
            K[:, side + nq + nv : side + nq + 2 * nv] = -sgn * h / 8 * Iv
        D[:nq, -1] = dh / 8 * (v0 - v1)
        D[nq : nq + nv, -1] = dh / 8 * (a0 - a1)
        D[nq + nv :, -1] = 1.5 * (v0 - v1) / h**2 * dh
        K[:, -1] = 1.5 * (q0 - q1) / h**2 * dh - dh / 8 * (a0 - a1)
        return q_c, v_c, qd_c, a_c, u_c, D, K

    def __call__(self, z):
        zv = float_values(z)
        nq, nv, nu = self.dyn.nq, self.dyn.nv, self.nu
        w = nq + 2 * nv + nu
        q_c, v_c, qd_c, a_c, u_c, D, K = self.midpoint(zv[: 2 * w + 1])
        lam = zv[2 * w + 1 :] if self.grip else None
        r, J, Jl, _, _ = self.dyn.evaluate(q_c, v_c, a_c, lam)
        Ju = np.zeros((nv, 2 * w + 1))
        for side in (0, w):
            Ju[:, side + nq + 2 * nv : side + w] = -0.5 * self.dyn.B
        dyn_jac = (J @ D + Ju) / self.s
        kin_jac = K / self.sv
        if self.grip:
            dyn_jac = np.hstack([dyn_jac, Jl / self.s])
            kin_jac = np.hstack([kin_jac, np.zeros((nq, len(lam)))])
        value = np.concatenate([(qd_c - v_c) / self.sv, (r - self.dyn.B @ u_c) / self.s])
        jac = np.vstack([kin_jac, dyn_jac])
        return with_gradient(z, value[self.rows], jac[self.rows])


def rows_without_base(plant) -> np.ndarray:
    """The collocation rows (of nq + nv) but the base's: its x, z kinematic and x, z, pitch
    dynamic rows, which the flight's invariants and the support's momentum theorems replace."""
    base = plant.GetJointByName("base")
    qx, qz = base.position_start(), base.position_start() + 1
    dyn = plant.num_positions() + base.velocity_start() + np.arange(3)
    drop = {qx, qz, *dyn.tolist()}
    return np.array(
        [i for i in range(plant.num_positions() + plant.num_velocities()) if i not in drop]
    )


class GripGap:
    """Constraint function on q: (p_WA - p_WB)[x, z] / length_scale = 0."""

    def __init__(self, dyn: InverseDynamics, length_scale: float = 0.1):
        self.dyn, self.s = dyn, length_scale

    def __call__(self, z):
        gap, G = self.dyn.gap(float_values(z))
        return with_gradient(z, gap / self.s, G / self.s)
