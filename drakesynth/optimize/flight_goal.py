"""The flight optimisation's goal, settings, solution and failure."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np

from drakesynth.optimize.flight_transcription import PointPair
from drakesynth.phases.flight import LANDING_POSTURE

__all__ = ["FlightInfeasible", "FlightGoal", "FlightOcpConfig", "FlightSolution"]


class FlightInfeasible(RuntimeError):
    """The solver found no trajectory meeting the goal; ``names`` lists the violated constraints."""

    def __init__(self, status: str, names: list[str]):
        self.status, self.names = status, names
        super().__init__(
            f"flight optimisation found no trajectory ({status}); violated constraints: "
            f"{violation_summary(names)}; the goal may need larger torques (--torque-scale), "
            "fewer rotations or more iterations (--max-iterations)"
        )


def violation_summary(names: list[str]) -> str:
    """Drake's violated-constraint names grouped by kind, with the knots where several are
    violated: "collocation at 40 knots (0-39), landing: feet at platform height"."""
    if not names:
        return "none reported (iteration or time limit)"
    groups: dict[str, list[int]] = {}
    for name in names:
        stem, at, rest = name.partition("@")
        groups.setdefault(stem, [])
        knot = re.match(r"\d+", rest)  # "collocation@17" or "collocation@17[3]"
        if at and knot and int(knot.group()) not in groups[stem]:
            groups[stem].append(int(knot.group()))
    parts = []
    for stem, knots in groups.items():
        if knots:
            knots.sort()
            where = f"{knots[0]}" if len(knots) == 1 else f"{knots[0]}-{knots[-1]}"
            parts.append(f"{stem} at {len(knots)} knot{'s' * (len(knots) > 1)} ({where})")
        else:
            parts.append(stem)
    return ", ".join(parts)


@dataclass
class FlightGoal:
    # backward turns of the pelvis at the landing, from upright: the target pitch is
    # 2 pi (round(take-off pitch / 2 pi) + rotations), so a take-off leaning L back turns
    # rotations - L / 2 pi from take-off (the synthesis' FlightRun.rotations counts from take-off)
    rotations: float = 4.0
    platform_height: float = 0.0  # m, world z of the platform top
    upright_tolerance_deg: float = 10.0
    landing: dict = field(default_factory=lambda: dict(LANDING_POSTURE))
    landing_tolerance: float = 0.3  # rad, per muscular hinge
    # rad/s: every muscular hinge's rate at the landing within +- this (None: free). The
    # flights optimised without it land with the tuck still opening at 40-60 rad/s (knee,
    # hip, ankle; measured), far past the 15-20 rad/s of a maximal jump's extension
    landing_rate: float | None = None
    # A short horizon [s] instead of the landing: the flight is cut there, its end must match the
    # initial guess's pelvis pitch (within the upright tolerance) and muscular posture (within
    # landing_tolerance), and the duration is fixed.
    horizon: float | None = None
    # (first, last, knee_min[, hip_min]): the knee flexed by at least knee_min [rad] at every
    # knot from first to last, the tuck of a tucked somersault, and with hip_min the hip
    # flexed by at least hip_min (hip <= -hip_min). Free, the power-bounded flights from the
    # showcase's take-off straightened the knee (-0.1 rad) and held a pike; with the knee
    # held alone, one from a take-off leaning 20 deg back opened the hip to +0.1 rad mid-tuck
    # (0.65-0.8 s, at 40 rad/s) and flexed it again before the opening (measured).
    tuck: tuple | None = None

    def __post_init__(self):
        if self.tuck is not None:
            first, last, *least = (*self.tuck, None, None)[: max(len(self.tuck), 3)]
            if not (None not in least and len(least) in (1, 2)
                    and int(first) == first and int(last) == last and 0 <= first <= last
                    and all(math.isfinite(x) and 0.0 < x < 2.6 for x in least)):  # fmt: skip
                raise ValueError(
                    "FlightGoal.tuck must be (first knot, last knot, least knee flexion[, "
                    f"least hip flexion], each in (0, 2.6) rad) with first <= last, got {self.tuck}"
                )
            self.tuck = (int(first), int(last), *map(float, least))
        if self.landing_rate is not None and not (
            math.isfinite(self.landing_rate) and self.landing_rate >= 0
        ):
            raise ValueError(
                f"FlightGoal.landing_rate must be a rate >= 0 in rad/s, got {self.landing_rate}"
            )

    def tucked_bounds(self, lo_q, hi_q, knee: int, hip: int, knots: int):
        """The position bounds ``(lo_q, hi_q)`` over the tuck: the knee's lower bound (index
        ``knee``) raised to the tuck's least knee flexion and, with a least hip flexion, the
        hip's upper bound (index ``hip``; flexion negative) lowered to minus it. Unchanged
        without a tuck."""
        if self.tuck is None:
            return lo_q, hi_q
        if self.tuck[1] >= knots:
            raise ValueError(f"FlightGoal.tuck ends at knot {self.tuck[1]}; the flight has {knots}")
        lo, hi = np.array(lo_q, dtype=float), np.array(hi_q, dtype=float)
        lo[knee] = max(lo[knee], self.tuck[2])
        if len(self.tuck) == 4:
            hi[hip] = min(hi[hip], -self.tuck[3])
        return lo, hi


@dataclass
class FlightOcpConfig:
    knots: int = 41
    cost: str = "effort"  # "effort" | "peak" | "power" (drakesynth.optimize.flight_costs)
    torque_scale: float = 1.0  # x published maxima (e.g. 1.5 for an eccentric allowance)
    # Torque scales solved first, largest first, each solution the next one's initial guess,
    # ending at torque_scale (continuation on the torque bounds); () solves torque_scale only.
    continuation: tuple = ()
    duration_bounds: tuple | None = None  # s; default 0.8-1.2 x the warm start's duration
    grip: tuple | None = None  # (first, last) knot of a hand-on-shank grip
    grip_shank_point: float = 0.25  # m from the ankle along the shank
    solver: str = "ipopt"  # or "snopt" (see the benchmark: IPOPT converged where SNOPT 7.4 stalled)
    tolerance: float = 1e-7  # major feasibility (scaled rows) / constraint tolerance
    optimality: float = 1e-5
    cost_weight: float = 1e-2  # objective scale against the (scaled) constraint rows
    # regulariser on the hinge accelerations, relative to the cost (flight_costs: 1e-3 x the
    # cost of 100 rad/s^2 on every hinge); 0 switches it off
    acceleration_weight: float = 1e-3
    max_iterations: int = 500
    # a continuation stage (or the final solve) that fails is retried after a solve at the
    # geometric mean of its scale and the last one solved, up to this many times in a row
    refinements: int = 0
    log_file: str | None = None  # the solver writes its log (print file) here as it runs
    solver_options: dict = field(default_factory=dict)  # extra options for the solver
    # ANATOMICAL_RANGES on the hinges the model leaves unbounded. Off by default: with them IPOPT
    # did not converge on the short-horizon test problem in 500 iterations although no range is
    # active at the solution found without them (an interior-point/L-BFGS difficulty not solved).
    anatomical_ranges: bool = False
    # rad taken off each finite hinge range at the knots: the programs through the knots
    # (quintics) pass a bound the knots sit on by up to 0.03 rad between them (measured)
    range_margin: float = 0.0
    # bound on the total positive joint power sum_j max(0, tau_j qdot_j) [W] at every knot and
    # collocation midpoint (drakesynth.optimize.flight_constraints.add_power_bound); None:
    # unbounded
    power_limit_w: float | None = None
    # the flight's first integrals also at every collocation midpoint (MidpointInvariants;
    # the transcription drops the midpoint base rows, which left the midpoint's base
    # acceleration free: flights below 2.5 x exploited it, measured)
    midpoint_invariants: bool = False
    # power limits [W] solved first, largest first, each above power_limit_w, at the first
    # torque scale (the continuation's first, else torque_scale); each solution the next
    # one's guess (continuation on the power bound)
    power_continuation: tuple = ()

    def __post_init__(self):
        if self.knots < 3:
            raise ValueError(f"FlightOcpConfig.knots must be >= 3, got {self.knots}")
        if not (math.isfinite(self.torque_scale) and self.torque_scale > 0):
            raise ValueError(f"torque_scale must be positive, got {self.torque_scale}")
        if self.power_limit_w is not None and not (
            math.isfinite(self.power_limit_w) and self.power_limit_w > 0
        ):
            raise ValueError(
                f"power_limit_w must be a positive power in W, got {self.power_limit_w}"
            )
        if not (math.isfinite(self.range_margin) and 0.0 <= self.range_margin < 0.2):
            raise ValueError(f"range_margin must be in [0, 0.2) rad, got {self.range_margin}")
        powers = tuple(float(p) for p in self.power_continuation)
        if powers and (
            self.power_limit_w is None
            or list(powers) != sorted(powers, reverse=True)
            or not all(math.isfinite(p) and p > self.power_limit_w for p in powers)
        ):
            raise ValueError(
                "power_continuation must list power limits above power_limit_w, largest first, "
                f"got {self.power_continuation} with power_limit_w {self.power_limit_w}"
            )  # fmt: skip
        self.power_continuation = powers
        if self.refinements < 0:
            raise ValueError(f"FlightOcpConfig.refinements must be >= 0, got {self.refinements}")
        if self.solver not in ("snopt", "ipopt"):
            raise ValueError(f"solver must be 'snopt' or 'ipopt', got {self.solver!r}")
        scales = tuple(float(s) for s in self.continuation)
        if not all(math.isfinite(s) and s > self.torque_scale for s in scales) or list(
            scales
        ) != sorted(scales, reverse=True):
            raise ValueError(
                "continuation must list torque scales above torque_scale, largest first, got "
                f"{self.continuation} with torque_scale {self.torque_scale}"
            )
        self.continuation = scales


@dataclass
class FlightSolution:
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    u: np.ndarray
    lam: np.ndarray  # (N, 2) grip force on the hand [N], zeros off the grip
    lam_c: np.ndarray  # (N - 1, 2) the same at the collocation midpoints
    status: str
    iterations: int
    wall_time: float
    cost: float
    violation: float  # largest violation of a (scaled) constraint row
    history: list  # SNOPT merit function per major iteration
    grip_pair: PointPair | None
