"""Does the optimised push-off hold? Its programs synthesised by eq. (8) on the rigid floor.

The solution's hinge trajectories become C2 quintic programs through its knots
(drakesynth.studies.flight_programs.programs_from_solution); the synthesis
(drakesynth.phases.rigid_support) runs them on the 16-DoF model from the solution's touchdown
state, the arch held at rest and the contact point held by a physical point constraint whose
multiplier is the floor's reaction, until that reaction's normal component falls to zero (the
synthesis's own take-off). The synthesis integrates the exact dynamics between the knots, so
where it agrees with the optimisation (take-off time, CoM velocity, central momentum, torques,
force) the transcription's truncation error did not carry the solution.
"""

from __future__ import annotations

import numpy as np

from drakesynth.engine.constraints import CoordinateProgram
from drakesynth.model.plant import HINGES
from drakesynth.model.torque_limits import torque_bounds
from drakesynth.optimize.support_checks import support_checks
from drakesynth.phases.rigid_support import RigidSupportConfig, simulate_rigid_support
from drakesynth.studies.flight_programs import programs_from_solution


def synthesise(plants, sol, contact_point: str, mu: float, max_wall_time: float = 120.0):
    """The RigidSupportRun of the solution's programs (module doc)."""
    q, v = plants.to_full(sol.q[:1], sol.v[:1])
    programs = [CoordinateProgram(j, p) for j, p in programs_from_solution(plants, sol).items()]
    T = float(sol.t[-1] - sol.t[0])
    config = RigidSupportConfig(points={contact_point: "xz"}, mu=mu, max_time=1.5 * T,
                                max_wall_time=max_wall_time)  # fmt: skip
    return simulate_rigid_support(np.r_[q[0], v[0]], programs, config)


def agreement(plants, sol, p_WP, run) -> dict:
    """The optimisation's take-off and peaks against the synthesis's (``run``)."""
    ocp = support_checks(plants, sol, p_WP)
    rec = run.record
    lo, hi = torque_bounds(plants.tau_names)
    cols = [HINGES.index(n) for n in plants.tau_names]
    tau = rec.tau[:, cols]
    ratio = np.abs(tau) / np.where(tau >= 0.0, hi, -lo)
    f = sum(rec.contact_force.values())
    weight = plants.plant.CalcTotalMass(plants.plant.CreateDefaultContext()) * 9.81
    return {
        "contact_time_s": [ocp["contact_time_s"], float(rec.t[-1] - rec.t[0])],
        "v_cm_takeoff": [ocp["v_cm_takeoff"], rec.v_WCcm[-1, [0, 2]].tolist()],
        "H_takeoff": [ocp["H_takeoff"], float(rec.H_back[-1])],
        "peak_torque_ratio": [max(ocp["peak_torque_ratio"].values()), float(ratio.max())],
        "peak_reaction_bw": [
            ocp["peak_reaction_bw"],
            float(np.max(np.hypot(f[:, 0], f[:, 2])) / weight),
        ],  # fmt: skip
        "least_normal_force_n": [ocp["least_normal_force_n"], float(f[:, 2].min())],
        "friction_ratio_synthesis": run.friction_ratio_max,
    }
