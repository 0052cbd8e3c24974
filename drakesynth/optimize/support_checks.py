"""What a solved support optimisation gives, checked by the theorems of momentum.

The contact force is the only external force but gravity, so over the contact

    m (v_WCm(T) - v_WCm(0)) = int_0^T (f + m g) dt,
    H(T) - H(0) = int_0^T ((p_WP - p_WCm) x f)_y dt          (H about the CoM, world y)

The integrals are taken by Simpson's rule on the knots and the collocation midpoints (the
transcription's own quadrature: its cubic v(t) meets Simpson's rule exactly), the CoM at a
midpoint from the transcription's cubic q_c. Both sides come from different variables (the
left from q and v, the right from the force multipliers), so a sign or factor error in the
transcription, or a force the dynamics did not see, shows as a residual; what remains is the
truncation error of the CoM, nonlinear in q, between the knots.
"""

from __future__ import annotations

import numpy as np

from drakesynth.model.torque_limits import torque_bounds
from drakesynth.optimize.flight_invariants import centroidal
from drakesynth.optimize.flight_transcription import cubic_midpoint

G_ACC = 9.81


def _simpson(y0, yc, y1, h):
    """Sum over the intervals of Simpson's rule: rows of knots 0..N-2, midpoints, 1..N-1."""
    return np.sum(h / 6.0 * (y0 + 4.0 * yc + y1), axis=0)


def support_checks(plants, sol, p_WP) -> dict:
    """The contact, the momentum theorems, the torque ratios and the power of a solution
    (FlightSolution of drakesynth.optimize.support_ocp.SupportOcp; p_WP (x, z) the point the
    foot stands on)."""
    plant = plants.plant
    ctx = plant.CreateDefaultContext()
    m = plant.CalcTotalMass(ctx)
    t, q, v, a, u = sol.t, sol.q, sol.v, sol.a, sol.u
    f, f_c = sol.lam, sol.lam_c
    h = float(t[1] - t[0])
    cen = np.array([centroidal(plant, ctx, qk, vk) for qk, vk in zip(q, v, strict=True)])
    q_c = cubic_midpoint(q[:-1], v[:-1], q[1:], v[1:], h)
    v_c = cubic_midpoint(v[:-1], a[:-1], v[1:], a[1:], h)
    cen_c = np.array([centroidal(plant, ctx, qk, vk) for qk, vk in zip(q_c, v_c, strict=True)])
    gvec = np.array([0.0, -G_ACC])
    impulse = _simpson(f[:-1], f_c, f[1:], h) + m * gvec * (t[-1] - t[0])
    dp = m * (cen[-1, 2:4] - cen[0, 2:4])

    def moment(c, force):  # ((p_WP - p_WCm) x f)_y = r_z f_x - r_x f_z
        r = np.asarray(p_WP)[None, :] - c[:, 0:2]
        return r[:, 1] * force[:, 0] - r[:, 0] * force[:, 1]

    ang = float(_simpson(moment(cen[:-1], f[:-1]), moment(cen_c, f_c), moment(cen[1:], f[1:]), h))
    dH = cen[-1, 4] - cen[0, 4]
    fz = np.r_[f[:, 1], f_c[:, 1]]
    fx = np.r_[f[:, 0], f_c[:, 0]]
    loaded = fz > 1.0
    lo, hi = torque_bounds(plants.tau_names)
    ratio = np.abs(u) / np.where(u >= 0.0, hi, -lo)
    qdot = v[:, plants.actuated_v]
    power = np.maximum(u * qdot, 0.0).sum(axis=1)
    return {
        "contact_time_s": float(t[-1] - t[0]),
        "least_normal_force_n": float(fz.min()),
        "largest_friction_ratio": float(np.max(np.abs(fx[loaded]) / fz[loaded], initial=0.0)),
        "peak_reaction_bw": float(np.max(np.hypot(fx, fz)) / (m * G_ACC)),
        "v_cm_touchdown": cen[0, 2:4].tolist(),
        "v_cm_takeoff": cen[-1, 2:4].tolist(),
        "H_touchdown": float(-cen[0, 4]),
        "H_takeoff": float(-cen[-1, 4]),
        "H_back": (-cen[:, 4]).tolist(),
        "linear_momentum_theorem_rel": float(
            np.linalg.norm(dp - impulse) / np.linalg.norm(impulse)
        ),
        "angular_momentum_theorem_rel": float(abs(dH - ang) / max(abs(ang), 1e-9)),
        "peak_torque_ratio": {n: float(ratio[:, j].max()) for j, n in enumerate(plants.tau_names)},
        "peak_positive_power_w": float(power.max()),
        "mean_positive_power_w": float(power.mean()),
    }
