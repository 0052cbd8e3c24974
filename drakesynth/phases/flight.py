"""The flight phase: a programmed tuck by non-stationary constraints, internal torques only.

After take-off only gravity acts, so with L = the floating-base rows and R = 0 (METHOD.md
section 2) the centre of mass follows a parabola and the central angular momentum stays
constant whatever the joints do.  Every hinge follows a C2 chain of quartic spans (eq. 11):
from its take-off angle and rate into the tuck, held, then opened into the landing posture.  The
opening time is not a constant: :func:`solve_opening_time` finds the one that lands the requested
number of backward rotations (pelvis angle change from take-off to landing), the landing being the
instant the lowest foot contact point comes back down to the platform's top.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.framework import EventStatus
from scipy.optimize import brentq

from drakesynth.errors import StudyError
from drakesynth.model.plant import make_plant, set_base_velocity_for
from drakesynth.phases.flight_diagram import FlightDiagram, LandingWitness  # re-exported
from drakesynth.phases.flight_programs import (  # re-exported
    LANDING_POSTURE,
    FlightConfig,
    hinge_programs,
)
from drakesynth.phases.flight_state import (  # re-exported
    PELVIS_CHAIN,
    pelvis_angle,
    rigid_takeoff_state,
    takeoff_vertical_velocity,
)

__all__ = [
    "LANDING_POSTURE",
    "PELVIS_CHAIN",
    "FlightConfig",
    "hinge_programs",
    "FlightRun",
    "pelvis_angle",
    "takeoff_vertical_velocity",
    "LandingWitness",
    "simulate_flight",
    "solve_opening_time",
    "rigid_takeoff_state",
]


@dataclass
class FlightRun:
    """What one flight simulation produced."""

    t_open: float
    landing_time: float
    rotations: float
    landing_state: np.ndarray
    samples_t: np.ndarray
    samples_x: np.ndarray
    samples_vdot: np.ndarray
    samples_tau: np.ndarray
    samples_power: np.ndarray
    samples_residual: np.ndarray
    wall_time: float
    steps: int
    solve_info: list = field(default_factory=list)  # (rank, rows, compatible) per sample


def simulate_flight(
    x0, t0, t_open, config: FlightConfig, record=False, meshcat=None, resume=None, watch=None
) -> FlightRun:
    """Flies from take-off state ``x0`` (plant order, nq + nv) at ``t0`` until landing
    (shown live in ``meshcat`` when given).  ``resume = (t, x)`` starts from a state of an earlier
    run of the same take-off at a time before both runs' openings (the programs coincide there).
    ``watch``: optional ``watch(plant, synthesizer) -> callable(root_context)`` called after
    every step (e.g. drakesynth.watch.sign_log.SignLog).
    """
    x0 = np.asarray(x0, dtype=float)
    if not np.isfinite(x0).all():
        raise ValueError("take-off state holds NaN or inf")
    flight = FlightDiagram(x0, t0, t_open, config, meshcat)
    plant, pc, g = flight.setup.plant, flight.plant_context, flight.gravity
    instance = flight.setup.human
    start = time.perf_counter()
    human = [instance]  # the human only: with meshcat the plant also holds the platform
    t_end_bound = t0 + 4.0 * (flight.t_apex - t0) + 1.0
    steps = 0
    history = {"t": [], "x": []}
    if resume is not None:
        if record or not t0 <= resume[0] <= t_open:
            raise ValueError("resume needs a time between take-off and the opening, without record")
        flight.context.SetTime(resume[0])
        plant.SetPositionsAndVelocities(pc, resume[1])
        flight.simulator.Initialize()

    def sample():
        history["t"].append(flight.context.get_time())
        history["x"].append(plant.GetPositionsAndVelocities(pc).copy())

    step_watch = None if watch is None else watch(plant, flight.synth)

    def monitor(context):
        if step_watch is not None:
            step_watch(context)
        if time.perf_counter() - start > config.max_wall_time:
            # (the plant, not a Python LeafSystem: Failed(<python system>) crashes pydrake 1.51)
            t = context.get_time()
            return EventStatus.Failed(plant, f"flight exceeded its wall-time budget at t={t:.3f} s")
        return EventStatus.DidNothing()

    flight.simulator.set_monitor(monitor)
    results = {"vdot": [], "tau": [], "power": [], "res": [], "solve": []}
    synth_context = flight.synth.GetMyContextFromRoot(flight.context)

    def sample_outputs():
        res = flight.synth.GetOutputPort("result").Eval(synth_context)
        results["vdot"].append(res.vdot.copy())
        results["tau"].append(
            flight.synth.GetOutputPort("joint_torques").Eval(synth_context).copy()
        )
        results["power"].append(
            flight.synth.GetOutputPort("joint_power").Eval(synth_context).copy()
        )
        results["res"].append(float(np.max(np.abs(res.position_residual), initial=0.0)))
        results["solve"].append((res.rank, res.num_rows, res.compatible))

    p0 = plant.CalcCenterOfMassPositionInWorld(pc, human)
    vcm0 = plant.CalcCenterOfMassTranslationalVelocityInWorld(pc, human)
    H0 = plant.CalcSpatialMomentumInWorldAboutPoint(pc, human, p0).rotational()[1]
    base = plant.GetJointByName("base", instance)

    def project():
        # Projection onto the flight invariants (METHOD.md section 1, drift stabilisation): the
        # parabola of the CoM and the constant central momentum, through the base alone.
        dt = flight.context.get_time() - t0
        q = plant.GetPositions(pc)
        p = plant.CalcCenterOfMassPositionInWorld(pc, human)
        q[base.position_start() : base.position_start() + 2] += (
            p0 + vcm0 * dt + 0.5 * g * dt**2 - p
        )[[0, 2]]
        plant.SetPositions(pc, q)
        set_base_velocity_for(plant, pc, instance, (vcm0 + g * dt)[[0, 2]], -H0)
        nonlocal steps
        steps += flight.simulator.get_integrator().get_num_steps_taken()
        flight.simulator.Initialize()

    sample()
    if record:
        sample_outputs()
    period = config.sample_period if record else 0.05
    t = flight.context.get_time()
    knots = [k for k in flight.knots if k > t]
    while True:
        t = min(t + period, t_end_bound, *knots[:1])
        knots = [k for k in knots if k > t]
        status = flight.simulator.AdvanceTo(t)
        landed = status.reason() == status.ReturnReason.kReachedTerminationCondition
        if record and config.project_invariants and not landed:
            project()  # before sampling, so the recorded v-dot belongs to the recorded state
        sample()
        if record:
            sample_outputs()
        if landed:
            break
        if flight.context.get_time() >= t_end_bound:
            raise StudyError(
                f"no landing before t = {t_end_bound:.2f} s (state at t = {t:.3f}); the landing "
                "posture never brings the feet down to the platform: check FlightConfig's postures"
            )
    wall = time.perf_counter() - start
    # The landing instant is the witness's: the lowest contact point at the platform's top.
    x_land = history["x"][-1]
    phi = pelvis_angle(
        np.array([x0[: plant.num_positions()], x_land[: plant.num_positions()]]), plant, instance
    )
    n = len(history["t"])
    return FlightRun(
        t_open=t_open,
        landing_time=history["t"][-1],
        rotations=(phi[1] - phi[0]) / (2 * math.pi),
        landing_state=x_land,
        samples_t=np.array(history["t"]),
        samples_x=np.array(history["x"]),
        samples_vdot=np.array(results["vdot"]) if record else np.zeros((n, 0)),
        samples_tau=np.array(results["tau"]) if record else np.zeros((n, 0)),
        samples_power=np.array(results["power"]) if record else np.zeros((n, 0)),
        samples_residual=np.array(results["res"]) if record else np.zeros(n),
        solve_info=results["solve"],
        wall_time=wall,
        steps=steps + flight.simulator.get_integrator().get_num_steps_taken(),
    )


def solve_opening_time(x0, t0, config: FlightConfig, progress=None) -> tuple[float, list]:
    """The opening time that lands ``config.rotations`` backward rotations (Brent's method)."""
    trials = []

    checkpoints = []  # (t, x) of the first run: every later run resumes before its opening

    seen = {}

    def miss(t_open):
        if t_open in seen:  # Brent's method asks for its bracket's ends again
            return seen[t_open]
        resume = max((c for c in checkpoints if c[0] <= t_open), default=None, key=lambda c: c[0])
        run = simulate_flight(x0, t0, t_open, config, resume=resume)
        if not checkpoints:
            checkpoints.extend(zip(run.samples_t, run.samples_x, strict=True))
        trials.append((t_open, run.rotations, run.landing_time))
        if progress:
            progress(
                f"  opening at {t_open - t0:.4f} s after take-off -> {run.rotations:.4f} rotations"
            )
        seen[t_open] = run.rotations - config.rotations
        return seen[t_open]

    earliest = t0 + config.tuck_duration + 1e-3
    # The latest sensible opening completes half the opening span before a ballistic landing;
    # rotations grow with the opening time, so bracket downward from there.
    setup = make_plant(platform=False)
    v_z = takeoff_vertical_velocity(setup.plant, setup.human, x0)
    g = -setup.plant.gravity_field().gravity_vector()[2]
    late = t0 + 2 * v_z / g - config.open_duration * 0.5
    if late <= earliest:
        raise StudyError(
            f"take-off vertical CoM velocity {v_z:.2f} m/s gives about {2 * v_z / g:.2f} s of "
            f"flight, too short to tuck ({config.tuck_duration} s) and open "
            f"({config.open_duration} s); the push-off must give more height"
        )
    if miss(late) < 0:
        raise StudyError(
            f"take-off angular momentum is too small for {config.rotations} rotations: even "
            f"opening at the last moment lands {trials[-1][1]:.3f}; the push-off must give more "
            "central angular momentum (a touchdown or push-off programs that take off with a "
            "larger H) or ask for fewer rotations"
        )
    early = late
    while True:
        early = max(earliest, early - 0.25)
        if miss(early) < 0:
            break
        if early == earliest:
            raise StudyError(
                f"even the earliest opening lands {trials[-1][1]:.3f} > {config.rotations} "
                "rotations; the push-off gives too much central angular momentum (a smaller "
                "touchdown H) or ask for more rotations"
            )
    t_open = brentq(miss, early, trials[-2][0] if len(trials) > 2 else late, xtol=5e-4, maxiter=30)
    return t_open, trials
