"""The theorems of momentum of the support phase as interval constraints of its optimisation.

In support the platform's force f = (f_x, f_z) at the fixed point p_WP and gravity are the only
external forces, so over every collocation interval [t_k, t_k + h]

    m (v_WCm(t_k+1) - v_WCm(t_k)) = int (f + m g) dt,
    H(t_k+1) - H(t_k) = int ((p_WP - p_WCm) x f)_y dt           (H about the CoM, world y)

each integral by Simpson's rule on the interval's knots and its Hermite-Simpson midpoint (the
state there from the transcription's cubics, drakesynth.optimize.flight_transcription; the
force there is the midpoint's own multiplier). As in the flight (flight_invariants), the
midpoint base rows of the collocation (x, z kinematic; x, z, pitch dynamic) are replaced by
these 3 rows: the base rows only meet the theorems to the truncation error of the CoM (nonlinear
in q), which an optimiser exploits. On a 5-knot static hold without them the optimised force
averaged 1.9 body weights while the CoM ended at rest, and the torques fell to an eighth of the
equilibrium's (measured). The CoM position's row, p_WCm(t_k+1) - p_WCm(t_k) = int v_WCm dt, is
left out: with the contact point held at the knots in position, velocity and acceleration it
is implied to the truncation error, and with it the equality rows lost rank (10 of 273 rows
below 1e-6 of the largest singular value on 7 knots; IPOPT's multipliers diverged, measured).
"""

from __future__ import annotations

import numpy as np

from drakesynth.optimize.flight_invariants import H_SCALE, V_SCALE, centroidal_jacobian
from drakesynth.optimize.flight_transcription import cubic_midpoint, float_values, with_gradient


class MomentumTheorems:
    """Constraint function on [q0, v0, a0, q1, v1, a1, T, f0, f_c, f1] of one interval of
    ``intervals``: the 3 rows of the module doc, scaled (1 m/s, 10 kg m^2/s)."""

    def __init__(self, plant, p_WP, intervals: int):
        self.plant, self.ctx = plant, plant.CreateDefaultContext()
        self.nq, self.nv, self.n = plant.num_positions(), plant.num_velocities(), intervals
        self.m = plant.CalcTotalMass(self.ctx)
        self.g = plant.gravity_field().gravity_vector()[[0, 2]]
        self.p_WP = np.asarray(p_WP, float)
        self.scale = np.array([V_SCALE, V_SCALE, H_SCALE])
        self._cache = {}  # (q, v) -> centroidal_jacobian: a knot ends one interval, starts the next

    def centroidal(self, q, v):
        key = q.tobytes() + v.tobytes()
        if key not in self._cache:
            if len(self._cache) > 256:
                self._cache.clear()
            self._cache[key] = centroidal_jacobian(self.plant, self.ctx, q, v)
        return self._cache[key]

    def __call__(self, z):
        zv = float_values(z)
        nq, nv, n = self.nq, self.nv, self.n
        split = np.cumsum([nq, nv, nv, nq, nv, nv, 1, 2, 2])
        q0, v0, a0, q1, v1, a1, T, f0, fc, f1 = np.split(zv, split)[:10]
        T = float(T[0])
        h = T / n
        q_c, v_c = cubic_midpoint(q0, v0, q1, v1, h), cubic_midpoint(v0, a0, v1, a1, h)
        (c0, J0), (c1, J1) = self.centroidal(q0, v0), self.centroidal(q1, v1)
        cc, Jc = centroidal_jacobian(self.plant, self.ctx, q_c, v_c)
        w = len(zv)
        starts, sizes = np.r_[0, split[:5]], (nq, nv, nv, nq, nv, nv)
        iq0, iv0, ia0, iq1, iv1, ia1 = (slice(s, s + k) for s, k in zip(starts, sizes, strict=True))
        iT = split[5]
        i_f = [slice(split[6 + j], split[6 + j] + 2) for j in range(3)]
        D0, D1, Dc = np.zeros((5, w)), np.zeros((5, w)), np.zeros((5, w))
        D0[:, iq0], D0[:, iv0] = J0[:, :nq], J0[:, nq:]
        D1[:, iq1], D1[:, iv1] = J1[:, :nq], J1[:, nq:]
        Jq, Jv = Jc[:, :nq], Jc[:, nq:]
        Dc[:, iq0], Dc[:, iq1] = 0.5 * Jq, 0.5 * Jq
        Dc[:, iv0], Dc[:, iv1] = h / 8 * Jq + 0.5 * Jv, -h / 8 * Jq + 0.5 * Jv
        Dc[:, ia0], Dc[:, ia1] = h / 8 * Jv, -h / 8 * Jv
        Dc[:, iT] = (Jq @ (v0 - v1) + Jv @ (a0 - a1)) / (8 * n)
        forces, points, D = (f0, fc, f1), (c0, cc, c1), (D0, Dc, D1)
        weights = (1.0, 4.0, 1.0)
        r = np.zeros(3)  # rows: CoM velocity x, z; central momentum
        J = np.zeros((3, w))
        # CoM velocity: v1 - v0 - h/6 sum w_i f_i / m - g h
        fsum = sum(wi * f for wi, f in zip(weights, forces, strict=True))
        r[0:2] = c1[2:4] - c0[2:4] - h / 6 * fsum / self.m - self.g * h
        J[0:2] = D1[2:4] - D0[2:4]
        for wi, sl in zip(weights, i_f, strict=True):
            J[0:2, sl] -= h / 6 * wi / self.m * np.eye(2)
        J[0:2, iT] -= (fsum / self.m / 6 + self.g) / n
        # central momentum: H1 - H0 - h/6 sum w_i ((p_WP - p_i) x f_i)_y
        Msum, dM = 0.0, np.zeros(w)
        for wi, c, d, f, sl in zip(weights, points, D, forces, i_f, strict=True):
            rx, rz = self.p_WP - c[0:2]
            Msum += wi * (rz * f[0] - rx * f[1])
            dM += wi * (f[1] * d[0] - f[0] * d[1])  # dM/dp_x = f_z, dM/dp_z = -f_x
            dM[sl] += wi * np.array([rz, -rx])
        r[2] = c1[4] - c0[4] - h / 6 * Msum
        J[2] = D1[4] - D0[4] - h / 6 * dM
        J[2, iT] -= Msum / (6 * n)
        return with_gradient(z, r / self.scale, J / self.scale[:, None])
