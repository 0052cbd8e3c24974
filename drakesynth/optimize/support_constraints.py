"""Constraint functions of the support optimisation (drakesynth.optimize.support_ocp): the
touchdown's and take-off's CoM velocity and central momentum, the held contact point's
velocity and acceleration, the force variables in kN, and the point pair of the contact."""

from __future__ import annotations

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable

from drakesynth.optimize.flight_invariants import centroidal, centroidal_jacobian
from drakesynth.optimize.flight_transcription import PointPair, float_values, with_gradient

F_SCALE = 1000.0  # N per unit of the contact force variables (kN)


class CentroidalVelocity:
    """Constraint function on [q, v]: (v_WCm x, z [m/s], H backward [kg m^2/s] / 10)."""

    SCALE = np.array([1.0, 1.0, -0.1])  # H_back = -H_y, rows of 10 kg m^2/s

    def __init__(self, plant):
        self.plant, self.ctx = plant, plant.CreateDefaultContext()
        self.nq = plant.num_positions()

    def value(self, q, v):
        return centroidal(self.plant, self.ctx, q, v)[2:5] * self.SCALE

    def __call__(self, z):
        zv = float_values(z)
        c, J = centroidal_jacobian(self.plant, self.ctx, zv[: self.nq], zv[self.nq :])
        return with_gradient(z, c[2:5] * self.SCALE, J[2:5] * self.SCALE[:, None])


class MomentumFalls:
    """Constraint function on [q_k, v_k, q_k+1, v_k+1]: H_back(k) - H_back(k+1) in rows of
    10 kg m^2/s; held >= 0 over every interval, the central momentum at no knot above the one
    before (the paper's Fig. 7 shows it falling throughout the support, not only between its
    ends; between the knots it is not bounded)."""

    def __init__(self, plant):
        self.cv = CentroidalVelocity(plant)
        self.n = plant.num_positions() + plant.num_velocities()
        self._last = (None, None)  # (knot state bytes, its (c, J)): interval k's second knot
        # is interval k+1's first, which the solver evaluates next

    def _centroidal(self, x):
        key = x.tobytes()
        if self._last[0] != key:
            cv = self.cv
            self._last = (key, centroidal_jacobian(cv.plant, cv.ctx, x[: cv.nq], x[cv.nq :]))
        return self._last[1]

    def __call__(self, z):
        zv, n, scale = float_values(z), self.n, self.cv.SCALE[2]
        (c0, J0), (c1, J1) = self._centroidal(zv[:n]), self._centroidal(zv[n:])
        value = np.array([(c0[4] - c1[4]) * scale])
        return with_gradient(z, value, np.hstack([J0[4:5], -J1[4:5]]) * scale)


def add_momentum_falls(prog, plant, q, v, rise_tol=0.0) -> None:
    """MomentumFalls >= -rise_tol [kg m^2/s] over every interval of the knots ``q``, ``v``
    (N x nq, N x nv)."""
    falls = MomentumFalls(plant)
    for k in range(len(q) - 1):
        x = np.concatenate([q[k], v[k], q[k + 1], v[k + 1]])
        prog.AddConstraint(falls, [-rise_tol / 10.0], [np.inf], x, f"momentum never rises@{k}")


class PointMotion:
    """Constraint function on [q, v, a]: the contact point's world (x, z) velocity G(q) v and
    acceleration G(q) a + Gdot v [m/s, m/s^2] (the pin's derivatives, held zero at every knot
    as in Posa, Kuindersma and Tedrake 2016: with the position held at the knots only, the
    point slid out and back between them, measured)."""

    EPS_Q = 1e-6

    def __init__(self, plant, pair: PointPair):
        self.plant, self.ctx = plant, plant.CreateDefaultContext()
        self.nq, self.nv = plant.num_positions(), plant.num_velocities()
        self.frame = plant.GetBodyByName(pair.body_a).body_frame()
        self.p_AQ = np.asarray(pair.p_AQ, float)

    def value(self, q, v, a):
        plant, ctx, W = self.plant, self.ctx, self.plant.world_frame()
        plant.SetPositions(ctx, q)
        plant.SetVelocities(ctx, v)
        G = plant.CalcJacobianTranslationalVelocity(
            ctx, JacobianWrtVariable.kV, self.frame, self.p_AQ, W, W
        )[[0, 2]]
        bias = plant.CalcBiasTranslationalAcceleration(
            ctx, JacobianWrtVariable.kV, self.frame, self.p_AQ, W, W
        )[[0, 2], 0]
        return np.r_[G @ v, G @ a + bias], G

    def __call__(self, z):
        zv = float_values(z)
        nq, nv = self.nq, self.nv
        cut = [nq, nq + nv]
        val, G = self.value(*np.split(zv, cut))
        J = np.zeros((4, len(zv)))
        for i in range(nq + nv):  # q: central differences; v: quadratic, so exact with unit steps
            e = np.zeros(len(zv))
            e[i] = self.EPS_Q if i < nq else 1.0
            J[:, i] = (self.value(*np.split(zv + e, cut))[0]
                       - self.value(*np.split(zv - e, cut))[0]) / (2 * e[i])  # fmt: skip
        J[2:4, nq + nv :] = G
        return with_gradient(z, val, J)


class InKilonewtons:
    """The constraint function ``f`` with its last ``count`` arguments given in kN (the force
    variables of the program are kN: IPOPT ignores a program's variable scaling, and forces of
    thousands of N beside angles of radians slowed it, measured)."""

    def __init__(self, f, count: int):
        self.f, self.count = f, count

    def __call__(self, z):
        s = np.ones(len(z))
        s[-self.count :] = F_SCALE
        return self.f(z * s)


def contact_position(plant, q, contact_point: str) -> np.ndarray:
    """World (x, z) [m] of the contact point (a name of CONTACT_POINTS) at positions q."""
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, q)
    return (
        plant.GetFrameByName(f"contact_{contact_point}").CalcPoseInWorld(ctx).translation()[[0, 2]]
    )


def contact_pair(plant, contact_point: str, p_WP) -> PointPair:
    """The contact point (a name of drakesynth.model.plant.CONTACT_POINTS, on its foot body)
    and the platform point p_WP (x, z) it stands on."""
    frame = plant.GetFrameByName(f"contact_{contact_point}")
    p_BC = frame.GetFixedPoseInBodyFrame().translation()
    return PointPair(frame.body().name(), p_BC, "world", np.array([p_WP[0], 0.0, p_WP[1]]))
