"""Flight trajectory optimisation: from a take-off state to an upright landing after N rotations.

The transcription (drakesynth.optimize.flight_transcription) runs on the welded flight plant
(drakesynth.optimize.flight_plant: 12 DoF, 9 muscular actuators, the base unactuated). Goal:

- start: the take-off state (mapped onto the welded plant), fixed;
- landing: every foot contact point at or above the platform top and their soft minimum
  (-eps ln sum exp(-(z_i - h)/eps), eps = 2 mm) at it, so the lowest point touches within 3 mm,
  every one of them moving down (else the feet graze the platform and the flight goes on);
  pelvis pitch within ``upright_tolerance_deg`` of upright after ``rotations`` backward turns;
  muscular hinges within ``landing_tolerance`` of the landing posture and, if
  ``landing_rate`` is given, their rates within +- landing_rate;
- joint ranges from the model (ANATOMICAL_RANGES where it has none) at every knot, torques
  within ``torque_scale`` x the published two-sided maxima (drakesynth.model.torque_limits),
  free final time within ``duration_bounds`` (the CoM parabola fixes the flight time once
  the landing posture's CoM height is chosen);
- optional grip: hand point on a shank point over a range of knots, its force in the dynamics;
- optional bound on the total positive joint power at every knot and collocation midpoint
  (``power_limit_w``).

An unsuccessful solve raises FlightInfeasible naming the violated constraints
(MathematicalProgramResult.GetInfeasibleConstraintNames), never returns a "solution".
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.solvers import MathematicalProgram

from drakesynth.model.torque_limits import torque_bounds
from drakesynth.optimize.flight_constraints import (  # re-exported
    ANATOMICAL_RANGES,
    P_UNIT,
    SOFTMIN_EPS,
    FeetDescending,
    FeetHeights,
    add_power_bound,
    joint_ranges,
)
from drakesynth.optimize.flight_costs import add_acceleration_regulariser, add_cost
from drakesynth.optimize.flight_goal import (  # re-exported
    FlightGoal,
    FlightInfeasible,
    FlightOcpConfig,
    FlightSolution,
)
from drakesynth.optimize.flight_guess import Guess, pelvis_coeffs, resample, truncate
from drakesynth.optimize.flight_invariants import KnotInvariants, MidpointInvariants
from drakesynth.optimize.flight_solve import (  # re-exported
    FlightOcpSolve,
    max_violation,
    parse_history,
)
from drakesynth.optimize.flight_transcription import (
    GripGap,
    InverseDynamics,
    KnotDynamics,
    PointPair,
    SegmentCollocation,
    cubic_midpoint,
    rows_without_base,
)

__all__ = [
    "SOFTMIN_EPS",
    "TAU_SCALE",
    "V_SCALE",
    "ANATOMICAL_RANGES",
    "joint_ranges",
    "FlightInfeasible",
    "FlightGoal",
    "FlightOcpConfig",
    "FlightSolution",
    "FeetHeights",
    "FlightOcp",
    "max_violation",
    "parse_history",
]

TAU_SCALE = 10.0  # N m, dynamics rows
V_SCALE = 1.0  # rad/s, kinematic rows


class FlightOcp(FlightOcpSolve):
    """The program for one take-off state x0 (welded plant, nq + nv) and one goal."""

    def __init__(self, plants, x0, goal: FlightGoal, config: FlightOcpConfig, guess: Guess):
        if goal.horizon is not None:
            guess = truncate(guess, goal.horizon)
        self.plants, self.goal, self.config, self.guess = plants, goal, config, guess
        plant = plants.plant
        nq, nv, nu, N = (
            plant.num_positions(),
            plant.num_velocities(),
            plant.num_actuators(),
            config.knots,
        )
        x0 = np.asarray(x0, float)
        if x0.shape != (nq + nv,) or not np.isfinite(x0).all():
            raise ValueError(f"take-off state must be {nq + nv} finite numbers, got {x0.shape}")
        prog = self.prog = MathematicalProgram()
        self.q, self.v = (
            prog.NewContinuousVariables(N, nq, "q"),
            prog.NewContinuousVariables(N, nv, "v"),
        )
        self.a, self.u = (
            prog.NewContinuousVariables(N, nv, "a"),
            prog.NewContinuousVariables(N, nu, "u"),
        )
        self.T = prog.NewContinuousVariables(1, "T")[0]
        grip = config.grip
        self.grip_knots = range(grip[0], grip[1] + 1) if grip else range(0)
        if grip and not 0 < grip[0] < grip[1] < N - 1:
            raise ValueError(f"grip knots {grip} must satisfy 0 < first < last < {N - 1}")
        self.pair = None
        if grip:
            self.pair = PointPair(
                "hand", np.array([0, 0, -0.09]), "shank", np.array([0, 0, config.grip_shank_point])
            )
        self.lam = prog.NewContinuousVariables(len(self.grip_knots), 2, "lam")
        self.lam_c = prog.NewContinuousVariables(max(len(self.grip_knots) - 1, 0), 2, "lam_c")
        dyn = InverseDynamics(plant, self.pair)
        knot = {g: KnotDynamics(dyn, TAU_SCALE, g) for g in (False, True)}
        rows = self.collocation_rows()
        seg = {
            g: SegmentCollocation(dyn, N - 1, TAU_SCALE, V_SCALE, g, rows) for g in (False, True)
        }
        gk = list(self.grip_knots)
        for k in range(N):
            z = [self.q[k], self.v[k], self.a[k], self.u[k]]
            g = k in gk
            z += [self.lam[gk.index(k)]] if g else []
            prog.AddConstraint(
                knot[g], np.zeros(nv), np.zeros(nv), np.concatenate(z), f"knot dynamics@{k}"
            )
        for k in range(N - 1):
            g = k in gk and k + 1 in gk
            z = [
                self.q[k],
                self.v[k],
                self.a[k],
                self.u[k],
                self.q[k + 1],
                self.v[k + 1],
                self.a[k + 1],
                self.u[k + 1],
                [self.T],
            ]
            z += [self.lam_c[gk.index(k)]] if g else []
            zeros = np.zeros(len(rows))
            prog.AddConstraint(seg[g], zeros, zeros, np.concatenate(z), f"collocation@{k}")
            # the end knot's first integrals replace the midpoint base rows (flight_invariants)
            prog.AddConstraint(
                KnotInvariants(plant, x0, k + 1, N - 1), np.zeros(5), np.zeros(5),
                np.concatenate([self.q[k + 1], self.v[k + 1], [self.T]]),
                f"flight invariants@{k + 1}",
            )  # fmt: skip
            if config.midpoint_invariants:  # and the midpoint's, in place of its base rows
                prog.AddConstraint(
                    MidpointInvariants(plant, x0, k, N - 1), np.zeros(5), np.zeros(5),
                    np.concatenate([self.q[k], self.v[k], self.a[k], self.q[k + 1],
                                    self.v[k + 1], self.a[k + 1], [self.T]]),
                    f"midpoint invariants@{k}",
                )  # fmt: skip
        gap = GripGap(dyn)
        for k in gk:
            prog.AddConstraint(gap, np.zeros(2), np.zeros(2), self.q[k], f"grip hand on shank@{k}")
        self._bounds(x0, nq)
        self.peak = add_cost(
            prog,
            config.cost,
            self.u,
            self.v[:, plants.actuated_v],
            self.T,
            self.lower,
            self.upper,
            config.cost_weight,
        )
        self.power_slack = self.power_slack_c = None
        if config.power_limit_w is not None:  # at the knots and the collocation midpoints
            act = plants.actuated_v
            self.power_slack, self.power_slack_c = add_power_bound(
                prog, self.u, self.v[:, act], config.power_limit_w, self.a[:, act], self.T
            )
        T_guess = float(self.guess.t[-1] - self.guess.t[0])
        add_acceleration_regulariser(
            prog, self.a[:, plants.actuated_v], T_guess / (N - 1),
            config.cost_weight * config.acceleration_weight,
        )  # fmt: skip
        self._scale_and_guess()

    def collocation_rows(self) -> np.ndarray:
        """Midpoint rows kept: all but the base's x, z kinematic and x, z, pitch dynamic rows."""
        return rows_without_base(self.plants.plant)

    def _bounds(self, x0, nq):
        plant, goal, config, prog = self.plants.plant, self.goal, self.config, self.prog
        N = config.knots
        prog.AddBoundingBoxConstraint(x0[:nq], x0[:nq], self.q[0]).evaluator().set_description(
            "take-off q"
        )
        prog.AddBoundingBoxConstraint(x0[nq:], x0[nq:], self.v[0]).evaluator().set_description(
            "take-off v"
        )
        lo_q, hi_q = joint_ranges(plant, config.anatomical_ranges)
        lo_q, hi_q = lo_q + config.range_margin, hi_q - config.range_margin  # inf stays inf
        # a take-off outside a range widens it to the take-off value (the given state must
        # stay feasible; inconsistent bounds on q[0] made IPOPT step to NaN, measured)
        lo_q, hi_q = np.minimum(lo_q, x0[:nq]), np.maximum(hi_q, x0[:nq])
        lo, hi = torque_bounds(self.plants.tau_names)
        self.lower, self.upper = lo * config.torque_scale, hi * config.torque_scale
        tucked = goal.tucked_bounds(lo_q, hi_q, *(plant.GetJointByName(n).position_start()
                                                   for n in ("knee", "hip")), N)  # fmt: skip
        for k in range(N):
            lo_k, hi_k = tucked if goal.tuck and goal.tuck[0] <= k <= goal.tuck[1] else (lo_q, hi_q)
            prog.AddBoundingBoxConstraint(lo_k, hi_k, self.q[k]).evaluator().set_description(
                f"joint range@{k}"
            )
            prog.AddBoundingBoxConstraint(
                self.lower, self.upper, self.u[k]
            ).evaluator().set_description(f"torque bounds@{k}")
        T_guess = float(self.guess.t[-1] - self.guess.t[0])
        T_lo, T_hi = config.duration_bounds or (0.8 * T_guess, 1.2 * T_guess)
        if goal.horizon is not None:
            T_lo = T_hi = goal.horizon
        prog.AddBoundingBoxConstraint(T_lo, T_hi, self.T).evaluator().set_description(
            "flight duration"
        )
        c = pelvis_coeffs(plant)
        tol = math.radians(goal.upright_tolerance_deg)
        if goal.horizon is not None:
            end = resample(plant, self.guess, 2).q[-1]
            self.pelvis_target = float(c @ end)
            landing = {
                n: end[plant.GetJointByName(n).position_start()] for n in self.plants.tau_names
            }
            label = "horizon end"
        else:
            phi0 = float(c @ x0[:nq])
            self.pelvis_target = 2 * math.pi * (round(phi0 / (2 * math.pi)) + goal.rotations)
            landing, label = goal.landing, "landing"
            feet = FeetHeights(plant, goal.platform_height)
            prog.AddConstraint(
                feet, np.zeros(5), np.r_[np.full(4, np.inf), 0.0], self.q[-1],
                "landing: feet at platform height",
            )  # fmt: skip
            prog.AddConstraint(
                FeetDescending(plant), np.full(4, -np.inf), np.zeros(4),
                np.concatenate([self.q[-1], self.v[-1]]), "landing: feet coming down",
            )  # fmt: skip
        prog.AddLinearConstraint(
            c[None, :], [self.pelvis_target - tol], [self.pelvis_target + tol], self.q[-1]
        ).evaluator().set_description(f"{label}: pelvis pitch (upright after rotations)")
        for name, angle in landing.items():
            if name not in self.plants.tau_names:
                continue
            i = plant.GetJointByName(name).position_start()
            lo_k = max(angle - goal.landing_tolerance, lo_q[i])
            hi_k = min(angle + goal.landing_tolerance, hi_q[i])
            prog.AddBoundingBoxConstraint(lo_k, hi_k, self.q[-1, i]).evaluator().set_description(
                f"{label} posture: {name}"
            )
        if goal.landing_rate is not None and goal.horizon is None:
            w = goal.landing_rate
            for name in self.plants.tau_names:
                i = plant.GetJointByName(name).velocity_start()
                prog.AddBoundingBoxConstraint(-w, w, self.v[-1, i]).evaluator().set_description(
                    f"landing rate: {name}"
                )

    def _scale_and_guess(self):
        prog, N = self.prog, self.config.knots
        g = resample(self.plants.plant, self.guess, N)
        for name in ("q", "v", "a", "u"):
            prog.SetInitialGuess(getattr(self, name), getattr(g, name))
        prog.SetInitialGuess(self.T, g.t[-1] - g.t[0])
        for var, s in ((self.v, 10.0), (self.a, 100.0), (self.u, 50.0)):
            for x in var.flat:
                prog.SetVariableScaling(x, s)
        if self.peak is not None:
            ratio = np.max(np.abs(g.u) / np.where(g.u >= 0, self.upper, -self.lower))
            prog.SetInitialGuess(self.peak, min(max(ratio, 0.05), 10.0))
        if self.power_slack is not None:
            act = self.plants.actuated_v
            v, a, h = g.v[:, act], g.a[:, act], (g.t[-1] - g.t[0]) / (N - 1)
            P = g.u * v / P_UNIT
            v_c = cubic_midpoint(v[:-1], a[:-1], v[1:], a[1:], h)
            P_c = 0.5 * (g.u[:-1] + g.u[1:]) * v_c / P_UNIT
            prog.SetInitialGuess(self.power_slack, np.maximum(P, 0.0))
            prog.SetInitialGuess(self.power_slack_c, np.maximum(P_c, 0.0))
        prog.SetInitialGuess(self.lam, np.zeros(self.lam.shape))
        prog.SetInitialGuess(self.lam_c, np.zeros(self.lam_c.shape))
