"""The push-off as a trajectory optimisation: the support phase with its contact force as a
decision variable (METHOD.md section 6, the support counterpart of flight_ocp).

Plant: the welded flight plant (drakesynth.optimize.flight_plant: 12 DoF, 9 muscular actuators,
the base unactuated). The balls of the feet (``SupportGoal.contact_point``) stand on the
platform top at the fixed world point p_WP = (x_P, h); the Hermite-Simpson transcription of
drakesynth.optimize.flight_transcription runs with the point pair (contact point, world point),
so its multiplier lambda = (f_x, f_z) is the platform's force on the foot, at every knot and
collocation midpoint:

    M a + C v - tau_g = B u + G(q)^T lambda,       G = d p_WC / dv  (2 x nv: world x, z)
    the theorems of momentum over every interval (drakesynth.optimize.support_theorems), in
    place of the midpoint base rows
    p_WC(q_k) = p_WP, G v_k = 0, G a_k + Gdot v_k = 0 at every knot (PointMotion)
    f_z >= 0,  |f_x| <= mu f_z  at knots and midpoints (never pulling, within friction), and
    f_z >= hold_force_bw m g at the knots before the take-off and the midpoints before the
    last interval (the contact held, below; over the last interval f_z falls to zero)
    lambda_(N-1) = 0 (the force has vanished at take-off; ``force_free_takeoff``)
    the heel at or above the top (z >= h - 1 mm)

Goal: the touchdown CoM velocity and central angular momentum H (backward +) as given, the
touchdown posture free within the joint ranges (or the hinges at ``touchdown_posture``) and
its hinge rates within ``touchdown_rate_limit``; at take-off the CoM velocity and H within
tolerances of a target take-off state (the one the flight needs; with ``takeoff_vx`` its v_x
anywhere in a range: no horizontal force acts in flight, so the rotation, the posture and the
landing do not depend on it, the landing point moves), the hinge rates within
``takeoff_rate_limit`` (the flight must stop them inside the ranges), with ``match_posture``
the target's hinge angles, rates and base pitch too, and, with ``H_falls``, the momentum at
take-off no larger than at touchdown (the paper's Fig. 7; ``H_never_rises``: no larger at
any knot than at the one before). The contact point is at rest at the
take-off, as on a rigid floor: a take-off state synthesised on the sprung platform (the foot
rising with the panel, the toe at 4.6 m/s in the showcase's) cannot be matched whole. Cost:
the peak torque ratio (drakesynth.optimize.flight_costs "peak"), or "track" (the motion nearest
the guess's hinge angles: a feasible start); optional bound on the total positive power.

The contact held: with f_z free to touch zero in mid-contact, a 13-knot solution's force fell
to 28 N at 0.09 s and the synthesis of its programs, whose contact ends where the force first
vanishes, took off there (H -15 against 118.9 kg m^2/s); with 0.1 m g it took off within 2e-6 s
of the optimisation (measured).

Left out: the touchdown impact (the point arrives at rest), the platform's spring (a rigid
top), the foot arch (welded) and a second contact point (the heel carries nothing: the ankle
holds all the moment). The toes are welded to the foot, so their tips are not kept above the
top (in the athlete they bend at the metatarsophalangeal joints).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from pydrake.solvers import MathematicalProgram

from drakesynth.errors import StudyError
from drakesynth.model.plant import contact_frames as feet_names
from drakesynth.model.torque_limits import torque_bounds
from drakesynth.optimize.flight_constraints import FeetHeights, add_power_bound, joint_ranges
from drakesynth.optimize.flight_costs import add_acceleration_regulariser, add_cost
from drakesynth.optimize.flight_guess import Guess
from drakesynth.optimize.flight_solve import FlightOcpSolve
from drakesynth.optimize.flight_transcription import (
    GripGap,
    InverseDynamics,
    KnotDynamics,
    SegmentCollocation,
    rows_without_base,
)
from drakesynth.optimize.support_constraints import (
    F_SCALE,
    CentroidalVelocity,
    InKilonewtons,
    PointMotion,
    add_momentum_falls,
    contact_pair,
    contact_position,
)
from drakesynth.optimize.support_goal import SupportGoal
from drakesynth.optimize.support_guess import set_initial_guess
from drakesynth.optimize.support_theorems import MomentumTheorems

TAU_SCALE, V_SCALE = 10.0, 1.0  # N m and rad/s per scaled dynamics and kinematic row
TRACK_RAD = 0.1  # rad, the unit of the tracking cost


@dataclass
class SupportOcpConfig:
    knots: int = 21
    torque_scale: float = 3.0  # x the published two-sided maxima
    duration_bounds: tuple = (0.12, 0.35)  # s
    touchdown_rate_limit: float = 15.0  # rad/s, every hinge at touchdown
    anatomical_ranges: bool = True
    power_limit_w: float | None = None
    cost: str = "peak"  # a cost of flight_costs, or "track": nearest to the guess's hinges
    solver: str = "snopt"  # IPOPT ran into 1000 iterations on 7 knots, SNOPT solved in 24 s
    # measured: at optimality 1e-4 a 13-knot stage, feasible at iteration 9, crept 80 more; at
    # feasibility 1e-6 a 21-knot one met its rows to 1.7e-6, then "numerical difficulties"
    tolerance: float = 1e-5
    optimality: float = 1e-2
    cost_weight: float = 1e-2
    acceleration_weight: float = 1e-3
    # stages that solved took 11-194 major iterations (13-41 knots); the feasible start: 1000
    max_iterations: int = 300
    log_file: str | None = None
    solver_options: dict = field(default_factory=dict)

    def __post_init__(self):
        # SNOPT's limited-memory Hessian with 100 updates, not its default 10: on 41 knots at
        # 2.2 x the default crept in steps of 5e-4 with the rows at 2e-3 (stopped after 96
        # iterations); with 100 it solved in 57 iterations, 122 s (a full-memory Hessian: 12 s
        # per iteration; measured)
        if self.solver == "snopt":
            self.solver_options = {"Hessian updates": 100, **self.solver_options}


class SupportOcp(FlightOcpSolve):
    """The program for one goal, warm-started from ``guess`` and the force samples ``lam``
    (N_guess, 2) [N] on the guess's times; ``solve()`` returns a FlightSolution whose ``lam``
    and ``lam_c`` are the platform's force on the foot [N] at the knots and midpoints (the
    program's variables are in kN, ``InKilonewtons``)."""

    def __init__(self, plants, goal: SupportGoal, config: SupportOcpConfig, guess: Guess, lam):
        self.plants, self.goal, self.config, self.guess = plants, goal, config, guess
        plant, N = plants.plant, config.knots
        if N < 3:
            raise ValueError(f"SupportOcpConfig.knots must be at least 3, got {N}")
        nq, nv, nu = plant.num_positions(), plant.num_velocities(), plant.num_actuators()
        prog = self.prog = MathematicalProgram()
        new = prog.NewContinuousVariables
        self.q, self.v, self.a = new(N, nq, "q"), new(N, nv, "v"), new(N, nv, "a")
        self.u = new(N, nu, "u")
        self.T = prog.NewContinuousVariables(1, "T")[0]
        self.lam = prog.NewContinuousVariables(N, 2, "f_contact")
        self.lam_c = prog.NewContinuousVariables(N - 1, 2, "f_contact_c")
        self.grip_knots = range(N)  # FlightOcpSolve returns lam, lam_c on these knots
        x_P = contact_position(plant, guess.q[0], goal.contact_point)[0]
        self.p_WP = np.array([x_P, goal.platform_height])
        self.pair = contact_pair(plant, goal.contact_point, self.p_WP)
        dyn = self.dyn = InverseDynamics(plant, self.pair)
        knot = InKilonewtons(KnotDynamics(dyn, TAU_SCALE, True), 2)
        rows = rows_without_base(plant)
        seg = InKilonewtons(SegmentCollocation(dyn, N - 1, TAU_SCALE, V_SCALE, True, rows), 2)
        theorems = InKilonewtons(MomentumTheorems(plant, self.p_WP, N - 1), 6)
        gap, motion = GripGap(dyn), PointMotion(plant, self.pair)
        for k in range(N):
            z = np.concatenate([self.q[k], self.v[k], self.a[k], self.u[k], self.lam[k]])
            prog.AddConstraint(knot, np.zeros(nv), np.zeros(nv), z, f"knot dynamics@{k}")
            prog.AddConstraint(gap, np.zeros(2), np.zeros(2), self.q[k], f"contact point@{k}")
            prog.AddConstraint(motion, np.zeros(4), np.zeros(4), z[: nq + 2 * nv],
                               f"contact point at rest@{k}")  # fmt: skip
        for k in range(N - 1):
            z = np.concatenate([self.q[k], self.v[k], self.a[k], self.u[k], self.q[k + 1],
                                self.v[k + 1], self.a[k + 1], self.u[k + 1], [self.T],
                                self.lam_c[k]])  # fmt: skip
            zeros = np.zeros(len(rows))
            prog.AddConstraint(seg, zeros, zeros, z, f"collocation@{k}")
            z = np.concatenate([self.q[k], self.v[k], self.a[k], self.q[k + 1], self.v[k + 1],
                                self.a[k + 1], [self.T], self.lam[k], self.lam_c[k],
                                self.lam[k + 1]])  # fmt: skip
            prog.AddConstraint(theorems, np.zeros(3), np.zeros(3), z, f"momentum theorems@{k}")
        self._contact_bounds()
        self._goal_bounds(nq)
        act = plants.actuated_v
        if config.cost == "track":
            self.peak = None
            self._add_tracking(act)
        else:
            self.peak = add_cost(prog, config.cost, self.u, self.v[:, act], self.T, self.lower,
                                 self.upper, config.cost_weight)  # fmt: skip
        self.power_slack = self.power_slack_c = None
        if config.power_limit_w is not None:
            self.power_slack, self.power_slack_c = add_power_bound(
                prog, self.u, self.v[:, act], config.power_limit_w, self.a[:, act], self.T
            )
        T_guess = float(guess.t[-1] - guess.t[0])
        add_acceleration_regulariser(prog, self.a[:, act], T_guess / (N - 1),
                                     config.cost_weight * config.acceleration_weight)  # fmt: skip
        set_initial_guess(self, np.asarray(lam, float))

    def _add_tracking(self, act):
        """sum_k sum_j ((q_kj - q_guess,kj) / TRACK_RAD)^2 over the hinges: the nearest motion
        to the guess that meets every constraint (a feasible start for the other costs)."""
        g, N = self.guess, self.config.knots
        t = np.linspace(g.t[0], g.t[-1], N)
        qg = np.array([np.interp(t, g.t, col) for col in g.q[:, act].T]).T
        Q = 2.0 * self.config.cost_weight / TRACK_RAD**2 * np.eye(len(act))
        for k in range(N):
            self.prog.AddQuadraticCost(Q, -Q @ qg[k], 0.5 * qg[k] @ Q @ qg[k], self.q[k, act])

    def solve(self, progress=print):
        """FlightOcpSolve.solve with the force (lam, lam_c) back in N."""
        sol = super().solve(progress)
        sol.lam *= F_SCALE
        sol.lam_c *= F_SCALE
        return sol

    def _contact_bounds(self):
        goal, prog = self.goal, self.prog
        cone = np.array([[0.0, 1.0], [1.0, -goal.mu], [-1.0, -goal.mu]])
        hi = np.array([np.inf, 0.0, 0.0])
        plant = self.plants.plant
        weight = -plant.CalcTotalMass(plant.CreateDefaultContext()) * plant.gravity_field(
        ).gravity_vector()[2]  # fmt: skip
        hold, N = goal.hold_force_bw * weight, self.config.knots
        # held: knots 0 .. N-2 and midpoints 0 .. N-3; the last interval's midpoint is free
        for rows, at, last in ((self.lam, "", N - 1), (self.lam_c, " midpoint", N - 2)):
            for k, f in enumerate(rows):
                lo = np.array([hold / F_SCALE if k < last else 0.0, -np.inf, -np.inf])
                prog.AddLinearConstraint(cone, lo, hi, f).evaluator().set_description(
                    f"contact force unilateral, in the friction cone{at}@{k}"
                )
        if goal.force_free_takeoff:
            prog.AddBoundingBoxConstraint(0.0, 0.0, self.lam[-1]).evaluator().set_description(
                "take-off: contact force vanished"
            )
        feet = FeetHeights(self.plants.plant, goal.platform_height)
        lo_f = np.full(5, -np.inf)
        lo_f[list(feet_names(self.plants.plant)).index("heel")] = -0.1  # rows of 0.01 m
        for k in range(self.config.knots):
            prog.AddConstraint(feet, lo_f, np.full(5, np.inf), self.q[k], f"feet above top@{k}")

    def _goal_bounds(self, nq):
        plant, goal, config, prog = self.plants.plant, self.goal, self.config, self.prog
        lo_q, hi_q = joint_ranges(plant, config.anatomical_ranges)
        x1 = None if goal.takeoff_state is None else np.asarray(goal.takeoff_state, float)
        if x1 is not None and goal.match_posture:  # a target outside a range widens it
            lo_q, hi_q = np.minimum(lo_q, x1[:nq]), np.maximum(hi_q, x1[:nq])
        lo, hi = torque_bounds(self.plants.tau_names)
        self.lower, self.upper = lo * config.torque_scale, hi * config.torque_scale
        for k in range(config.knots):
            prog.AddBoundingBoxConstraint(lo_q, hi_q, self.q[k]).evaluator().set_description(
                f"joint range@{k}"
            )
            prog.AddBoundingBoxConstraint(self.lower, self.upper, self.u[k])
        prog.AddBoundingBoxConstraint(*config.duration_bounds, self.T)
        cv = CentroidalVelocity(plant)
        td = np.r_[goal.v_cm_touchdown, goal.H_touchdown / 10.0]
        prog.AddConstraint(cv, td, td, np.concatenate([self.q[0], self.v[0]]),
                           "touchdown: CoM velocity and momentum")  # fmt: skip
        act = self.plants.actuated_v
        if goal.touchdown_posture is not None:
            qi = [plant.GetJointByName(n).position_start() for n in self.plants.tau_names]
            q0 = np.asarray(goal.touchdown_posture, float)[qi]
            prog.AddBoundingBoxConstraint(q0, q0, self.q[0, qi]).evaluator().set_description(
                "touchdown posture")  # fmt: skip
        w = config.touchdown_rate_limit
        prog.AddBoundingBoxConstraint(-w, w, self.v[0, act]).evaluator().set_description(
            "touchdown hinge rates"
        )
        end = np.concatenate([self.q[-1], self.v[-1]])
        lo_e, hi_e = np.full(3, -np.inf), np.full(3, np.inf)
        if goal.H_falls or goal.H_never_rises:
            hi_e[2] = goal.H_touchdown / 10.0
        if goal.H_never_rises:
            add_momentum_falls(prog, plant, self.q, self.v, goal.H_rise_tol)
        if goal.takeoff_rate_limit is not None and not goal.match_posture:
            w = goal.takeoff_rate_limit
            rates = prog.AddBoundingBoxConstraint(-w, w, self.v[-1, act])
            rates.evaluator().set_description("take-off hinge rates")
        if x1 is not None:
            ref = cv.value(x1[:nq], x1[nq:])
            tol = np.r_[goal.v_cm_tol, goal.v_cm_tol, goal.H_tol / 10.0]
            lo_e, hi_e = np.maximum(lo_e, ref - tol), np.minimum(hi_e, ref + tol)
        if goal.takeoff_vx is not None:
            lo_e[0], hi_e[0] = goal.takeoff_vx
        if x1 is not None and goal.match_posture:
            pitch = plant.GetJointByName("base").position_start() + 2
            names = self.plants.tau_names
            qi = np.r_[pitch, [plant.GetJointByName(n).position_start() for n in names]]
            a_tol, r_tol = goal.angle_tol, goal.rate_tol
            posture = prog.AddBoundingBoxConstraint(x1[qi] - a_tol, x1[qi] + a_tol, self.q[-1, qi])
            posture.evaluator().set_description("take-off posture")
            iv = nq + act
            rates = prog.AddBoundingBoxConstraint(x1[iv] - r_tol, x1[iv] + r_tol, self.v[-1, act])
            rates.evaluator().set_description("take-off hinge rates")
        if np.any(lo_e > hi_e):
            raise StudyError(
                f"the take-off needs H = {10 * lo_e[2]:.1f}-{10 * hi_e[2]:.1f} kg m^2/s at most "
                f"{10 * hi_e[2]:.1f} (H_falls, H_never_rises: no more than at touchdown): give "
                "a touchdown momentum above the take-off's (--H) or drop --H-falls and "
                "--H-never-rises"
            )
        prog.AddConstraint(cv, lo_e, hi_e, end, "take-off: CoM velocity and momentum")
