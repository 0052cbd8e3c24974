"""The warm start of the support optimisation: the eq. (8) synthesis of a push-off.

The synthesised push-off (drakesynth.phases.push_off, the 16-DoF model on the sprung platform)
is mapped sample by sample onto the welded flight plant (FlightPlants.to_flight keeps the CoM,
its velocity and the central momentum), its muscular torques kept, its accelerations mapped
(the talocalcaneal acceleration added to the base pitch's), and the summed force of the four
contact points (x, z) taken as the guess of the single contact force. ``pinned`` then moves
each sample so that the optimisation's contact point stands where it does at touchdown, on
the platform's top: the synthesised foot sinks with the sprung panel (3.5 cm at the showcase's
peak) and rolls, which the rigid, pinned contact of the optimisation does not.
``set_initial_guess`` samples a guess onto a program's knots and midpoints.
"""

from __future__ import annotations

import numpy as np

from drakesynth.model.plant import HINGES
from drakesynth.optimize.flight_guess import Guess
from drakesynth.optimize.support_constraints import F_SCALE, contact_position


def guess_from_push_off(plants, record, takeoff_time: float) -> tuple[Guess, np.ndarray]:
    """(Guess on the record's samples up to take-off, contact force (N, 2) [N] on the foot)."""
    keep = record.t <= takeoff_time
    if keep.sum() < 3:
        raise ValueError("the push-off record has fewer than 3 samples before its take-off")
    t = record.t[keep] - record.t[0]
    x_full = np.hstack([record.q[keep], record.v[keep]])
    x = np.array([plants.to_flight(xk) for xk in x_full])
    nq = plants.nq
    a = np.zeros((len(t), plants.plant.num_velocities()))
    a[:, plants.v_index] = record.vdot[keep][:, plants.v_map]
    tc_v = plants.full.GetJointByName("talocalcaneal").velocity_start()
    pitch_v = plants.plant.GetJointByName("base").velocity_start() + 2
    a[:, pitch_v] += record.vdot[keep][:, tc_v]
    u = record.tau[keep][:, [HINGES.index(n) for n in plants.tau_names]]
    lam = sum(f[keep][:, [0, 2]] for f in record.contact_force.values())
    return Guess(t, x[:, :nq], x[:, nq:], a, u), lam


def pinned(plants, guess: Guess, contact_point: str, height: float = 0.0) -> Guess:
    """``guess`` with every sample's base translated so that ``contact_point`` (a name of
    drakesynth.model.plant.CONTACT_POINTS) is at its first sample's x and at ``height``."""
    plant = plants.plant
    base = plant.GetJointByName("base").position_start()
    q = guess.q.copy()
    target = np.array([contact_position(plant, q[0], contact_point)[0], height])
    for k in range(len(q)):
        q[k, base : base + 2] += target - contact_position(plant, q[k], contact_point)
    return Guess(guess.t, q, guess.v, guess.a, guess.u)


def set_initial_guess(ocp, lam) -> None:
    """Sets a SupportOcp's initial guess: its ``guess`` and the force samples ``lam`` (N, 2) [N]
    on the guess's times, sampled at the knots and midpoints, and its variable scaling."""
    prog, g, N = ocp.prog, ocp.guess, ocp.config.knots
    t = np.linspace(g.t[0], g.t[-1], N)
    t_c = 0.5 * (t[:-1] + t[1:])

    def at(times, x):
        return np.array([np.interp(times, g.t, col) for col in x.T]).T

    for name in ("q", "v", "a", "u"):
        prog.SetInitialGuess(getattr(ocp, name), at(t, getattr(g, name)))
    prog.SetInitialGuess(ocp.T, g.t[-1] - g.t[0])
    prog.SetInitialGuess(ocp.lam, at(t, lam) / F_SCALE)
    prog.SetInitialGuess(ocp.lam_c, at(t_c, lam) / F_SCALE)
    for var, s in ((ocp.v, 10.0), (ocp.a, 100.0), (ocp.u, 50.0)):
        for x in var.flat:
            prog.SetVariableScaling(x, s)
    if ocp.peak is not None:
        u = at(t, g.u)
        ratio = np.max(np.abs(u) / np.where(u >= 0, ocp.upper, -ocp.lower))
        prog.SetInitialGuess(ocp.peak, min(max(ratio, 0.05), 10.0))
    if ocp.power_slack is not None:
        prog.SetInitialGuess(ocp.power_slack, np.ones(ocp.power_slack.shape))
        prog.SetInitialGuess(ocp.power_slack_c, np.ones(ocp.power_slack_c.shape))
