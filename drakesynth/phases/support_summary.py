"""The support phase's summary: contact time, take-off state, peaks, admissibility of the
contact forces, the energy budget and the theorems of momentum."""

from __future__ import annotations

import numpy as np

from drakesynth.model.plant import ARCH_JOINTS, CONTACT_POINTS, HINGES, MUSCLE_JOINTS
from drakesynth.phases.momentum_theorems import gravity_of, momentum_theorem_errors

#: Hinges from the calcaneus (base) to the thorax: its world pitch is theta + their sum.
TRUNK_CHAIN = ("talocalcaneal", "ankle", "knee", "hip", "lumbar", "thoracic")


def trapezoid_work(power, t) -> np.ndarray:
    """Cumulative work [J] of a power series (N, ...) sampled at t (N,)."""
    steps = 0.5 * (power[1:] + power[:-1]) * np.diff(t).reshape((-1,) + (1,) * (power.ndim - 1))
    return np.concatenate([np.zeros((1,) + power.shape[1:]), np.cumsum(steps, axis=0)])


def admissibility(record, mu: float) -> dict:
    """Per contact point: the smallest normal force [N] and the largest excess of the
    tangential force over the friction cone, |F_t| - mu F_n [N], over the samples (None
    where mu is infinite: a held point has no cone)."""
    out = {}
    for n in CONTACT_POINTS:
        F = record.contact_force[n]
        Ft = np.linalg.norm(F[:, :2], axis=1)
        excess = float((Ft - mu * F[:, 2]).max()) if np.isfinite(mu) else None
        out[n] = {"min_normal_n": float(F[:, 2].min()), "max_cone_excess_n": excess}
    return out


def summarize(record, extra, samples, setup, end: int, mu: float) -> dict:
    """The numbers a biomechanist checks after a push-off (support samples 0..end)."""
    plant, human = setup.plant, setup.human
    gravity = gravity_of(plant)
    mass = plant.CalcTotalMass(plant.CreateDefaultContext(), [human])
    Fz = sum(record.contact_force[n][:, 2] for n in CONTACT_POINTS)
    touch = int(np.argmax(Fz > 5.0)) if np.any(Fz > 5.0) else 0
    bw = mass * float(np.linalg.norm(gravity))
    sl = slice(0, end + 1)
    muscle = [HINGES.index(j) for j in MUSCLE_JOINTS]
    arch = [HINGES.index(j) for j in ARCH_JOINTS]
    work = trapezoid_work(record.power[sl], record.t[sl])
    w_contact = trapezoid_work(extra["contact_power"][sl], record.t[sl])[-1]
    context = plant.CreateDefaultContext()

    def energy(i):
        plant.SetPositionsAndVelocities(context, human, np.r_[record.q[i], record.v[i]])
        return plant.CalcKineticEnergy(context), -mass * gravity @ record.p_WCcm[i]

    (ke0, pe0), (ke1, pe1) = energy(0), energy(end)
    q = record.q
    trunk = q[end, 2] + sum(q[end, record.q_names.index(j)] for j in TRUNK_CHAIN)
    return {
        "touchdown_time": float(record.t[touch]),
        "takeoff_time": float(record.t[end]),
        "contact_time": float(record.t[end] - record.t[touch]),
        "v_cm_touchdown": record.v_WCcm[0, [0, 2]].tolist(),
        "v_cm_takeoff": record.v_WCcm[end, [0, 2]].tolist(),
        "H_back_touchdown": float(record.H_back[0]),
        "H_back_takeoff": float(record.H_back[end]),
        "H_back_change": float(record.H_back[end] - record.H_back[0]),
        "H_back_min": float(record.H_back[sl].min()),
        "trunk_pitch_takeoff_deg": float(np.degrees(trunk)),
        "peak_reaction_bw": float(Fz[sl].max() / bw),
        "peak_point_force_n": {
            n: float(np.linalg.norm(record.contact_force[n][sl], axis=1).max())
            for n in CONTACT_POINTS
        },
        "peak_depth_m": {
            n: float(max(0.0, np.nanmax(extra["panel"][sl, 0] - record.p_WContact[n][sl, 2])))
            for n in CONTACT_POINTS
        },
        "peak_panel_deflection_m": float(-extra["panel"][sl, 0].min()),
        "admissibility": admissibility(record, mu),
        "peak_torque_nm": {j: float(np.abs(record.tau[sl, HINGES.index(j)]).max()) for j in HINGES},
        "peak_power_w": {
            j: float(np.abs(record.power[sl, HINGES.index(j)]).max()) for j in MUSCLE_JOINTS
        },
        "arch_max_rad": {j: float(q[sl, 3 + k].max()) for k, j in enumerate(ARCH_JOINTS)},
        "arch_takeoff_rad": {j: float(q[end, 3 + k]) for k, j in enumerate(ARCH_JOINTS)},
        "energy_j": {
            "kinetic_touchdown": ke0,
            "kinetic_takeoff": ke1,
            "potential_change": pe1 - pe0,
            "muscle_work": float(work[-1, muscle].sum()),
            "muscle_positive_work": float(np.clip(np.diff(work[:, muscle], axis=0), 0, None).sum()),
            "arch_work": float(work[-1, arch].sum()),
            "contact_work": float(w_contact),
        },
        "residual_max": float(record.residual_max[sl].max()),
        "momentum_theorem_error": momentum_theorem_errors(record, samples, mass, gravity, end),
    }
