"""One flight optimisation study: take-off -> eq. (8) synthesis (warm start) -> OCP -> checks.

``optimise_flight`` runs the synthesis of the same flight (drakesynth.phases.flight: the opening
time that lands the rotations), maps it onto the welded flight plant as the initial guess (or
uses the naive guess), solves the OCP and checks the result against the plant.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from drakesynth.model.plant import HINGES, make_plant, set_posture
from drakesynth.optimize.flight_check import check_against_plant
from drakesynth.optimize.flight_costs import evaluate_costs
from drakesynth.optimize.flight_guess import (
    Guess,
    guess_from_run,
    naive_guess,
    resample,
    truncate,
)
from drakesynth.optimize.flight_ocp import FlightGoal, FlightInfeasible, FlightOcp, FlightOcpConfig
from drakesynth.optimize.flight_plant import make_flight_plants
from drakesynth.phases.flight import (
    FlightConfig,
    rigid_takeoff_state,
    simulate_flight,
    solve_opening_time,
)

#: The default path to the published maxima: each scale's solution warm-starts the next. From
#: the showcase's take-off without joint ranges the 4-rotation flight at 1 x failed at 500
#: iterations when solved directly and was found along (100, 10, 5, 3, 2, 1.5); with every
#: hinge in its anatomical range the step 10 -> 5 failed at 500 iterations (with and without
#: the grip) where 10 -> 7 -> 5 solved, hence the finer steps (measured).
CONTINUATION = (100.0, 10.0, 7.0, 5.0, 3.5, 2.5, 2.0, 1.5, 1.25)


@dataclass
class FlightStudy:
    plants: object
    run: object  # the synthesised FlightRun
    ocp: FlightOcp
    solution: object
    check: dict
    costs: dict  # optimised
    guess_costs: dict  # the warm start (synthesis) on the same knots
    guess_tau: np.ndarray  # synthesised muscular torques on the knots
    synthesis_time: float
    #: (torque scale, status, iterations, wall time [s], power limit [W] or None) of every
    #: solve, the continuation's stages first, the final one last
    stages: list = field(default_factory=list)


def rigid_takeoff(v_z=6.0, H=85.0, v_x=-0.3):
    """The take-off of systems/flight.py: arms overhead, leaning back 0.35 rad, hinges at rest,
    CoM velocity (v_x, v_z) [m/s] and central momentum H [kg m^2/s, backward +]."""
    setup = make_plant(platform=False)
    plant, ctx = setup.plant, setup.plant.CreateDefaultContext()
    set_posture(plant, ctx, {"shoulder": 2.5, "ankle": 0.3}, base=(0.0, 0.03, 0.35))
    return rigid_takeoff_state(plant, setup.human, plant.GetPositions(ctx), (v_x, v_z), H)


def takeoff_state(study_npz=None, v_z=None, H=85.0, v_x=-0.3, progress=print):
    """(x0, t0), the take-off a flight is optimised from: a study's (``study_npz``: the last
    support sample of the motion.npz it wrote), a rigid one (:func:`rigid_takeoff`, when
    ``v_z`` is given) or, by default, the showcase's push-off."""
    if study_npz is not None:
        from drakesynth.outputs.results import read_results

        record, _ = read_results(Path(study_npz).parent)
        i = np.flatnonzero(record.phase_mask("support"))[-1]
        return np.concatenate([record.q[i], record.v[i]]), float(record.t[i])
    if v_z is not None:
        return rigid_takeoff(v_z, H, v_x), 0.0
    from drakesynth.phases.support import run_push_off
    from drakesynth.studies.push_off_programs import push_off_config
    from drakesynth.studies.somersault import SomersaultConfig

    if progress:
        progress("support phase (the showcase's push-off) for the take-off state ...")
    support = run_push_off(push_off_config(SomersaultConfig.push_off_programs))
    return support.takeoff_state, support.takeoff_time


def synthesise(x0_full, t0, flight: FlightConfig, t_open=None, progress=print):
    """The recorded eq. (8) flight; the opening time is solved unless given."""
    if t_open is None:
        t_open, _ = solve_opening_time(x0_full, t0, flight, progress=progress)
    return simulate_flight(x0_full, t0, t_open, flight, record=True)


def optimise_flight(
    x0_full,
    t0: float,
    goal: FlightGoal,
    config: FlightOcpConfig,
    flight: FlightConfig | None = None,
    warm_start: bool = True,
    t_open=None,
    run=None,
    progress=print,
    on_stage=None,
) -> FlightStudy:
    """Solves the flight from take-off state ``x0_full`` (16-DoF, nq + nv) at ``t0``.
    The stages: ``config.power_continuation``'s power limits at the first torque scale (the
    continuation's first, else torque_scale), then the torque continuation at
    ``config.power_limit_w``, then ``config`` itself. ``on_stage(stage, solution, plants)``
    (``stage`` the stage's FlightOcpConfig) is called after each stage before the last one
    solved (so a caller keeps the lowest stage reached when a later one fails)."""
    start = time.perf_counter()
    flight = flight or FlightConfig(rotations=goal.rotations, platform_height=goal.platform_height)
    if run is None:
        if progress:
            progress("synthesising the flight (eq. 8) for the warm start ...")
        run = synthesise(x0_full, t0, flight, t_open, progress=None)
    synthesis_time = time.perf_counter() - start
    plants = make_flight_plants()
    x0 = plants.to_flight(x0_full)
    guess = guess_from_run(plants, run)
    if goal.horizon is not None:
        guess = truncate(guess, goal.horizon)
    reference = resample(plants.plant, guess, config.knots)
    if not warm_start:
        duration = goal.horizon or float(guess.t[-1] - guess.t[0])
        guess = naive_guess(plants, x0, duration, goal.rotations, config.knots)
        guess.t = guess.t + reference.t[0]
    first = config.continuation[0] if config.continuation else config.torque_scale
    pending = ([dict(torque_scale=first, power_limit_w=p) for p in config.power_continuation]
               + [dict(torque_scale=c) for c in config.continuation] + [None])  # fmt: skip
    stages, last, refined = [], None, 0
    while pending:  # each stage's solution is the next one's guess; None: the final solve
        item = pending[0]
        stage = config if item is None else dataclasses.replace(
            config, continuation=(), power_continuation=(), **item)  # fmt: skip
        ocp = FlightOcp(plants, x0, goal, stage, guess)
        if progress:
            progress(f"continuation: solving at {stage.torque_scale:.3g} x the published maxima"
                     f"{_power(stage)} ..." if item is not None else
                     f"solving with {config.solver}: {config.knots} knots, "
                     f"{ocp.prog.num_vars()} variables, cost {config.cost!r}, warm start "
                     f"{'synthesis' if warm_start else 'naive'}")  # fmt: skip
        try:
            sol = ocp.solve(progress=progress)
        except FlightInfeasible as err:
            between = refined_stage(last, stage, refined, config.refinements)
            if between is None or err.status.startswith("empty bounds"):
                err.stages, err.reached = stages, (guess if stages else None)
                raise
            if progress:
                progress(f"continuation: {_label(stage)} not solved ({err.status}); solving "
                         f"{_label(dataclasses.replace(stage, **between))} first")  # fmt: skip
            pending.insert(0, between)
            refined += 1
            continue
        pending.pop(0)
        last, refined = stage, 0
        if item is not None:
            stages.append(_stage_row(stage, sol))
            if on_stage is not None:
                on_stage(stage, sol, plants)
        guess = Guess(sol.t, sol.q, sol.v, sol.a, sol.u)
    check = check_against_plant(plants, sol)
    act = plants.actuated_v
    costs = evaluate_costs(sol.t, sol.u, sol.v[:, act], ocp.lower, ocp.upper)
    guess_costs = evaluate_costs(
        reference.t, reference.u, reference.v[:, act], ocp.lower, ocp.upper
    )
    return FlightStudy(
        plants, run, ocp, sol, check, costs, guess_costs, reference.u, synthesis_time,
        stages + [_stage_row(config, sol)],
    )  # fmt: skip


def _power(stage) -> str:
    limit = stage.power_limit_w
    return "" if limit is None else f", total positive power <= {limit:.0f} W"


def _label(stage) -> str:
    return f"{stage.torque_scale:.3g} x{_power(stage)}"


def _stage_row(stage, sol) -> tuple:
    return (stage.torque_scale, sol.status, sol.iterations, sol.wall_time, stage.power_limit_w)


def refined_stage(last, failed, refined: int, refinements: int) -> dict | None:
    """The stage (torque_scale and power_limit_w) to solve before retrying the stage config
    ``failed`` after ``last`` (the last one solved, None if none): the geometric mean of
    their torque scales (:func:`refined_scale`), or, between stages at one torque scale, of
    their power limits; None when no step is left."""
    if last is None:
        return None
    scale = refined_scale(last.torque_scale, failed.torque_scale, refined, refinements)
    if scale is not None:
        return dict(torque_scale=scale, power_limit_w=failed.power_limit_w)
    p0, p1 = last.power_limit_w, failed.power_limit_w
    if p0 is None or p1 is None or not math.isclose(last.torque_scale, failed.torque_scale):
        return None
    power = refined_scale(p0, p1, refined, refinements)
    return None if power is None else dict(torque_scale=failed.torque_scale, power_limit_w=power)


def refined_scale(solved, failed, refined: int, refinements: int):
    """The torque scale to solve before retrying ``failed``: the geometric mean of it and the
    last scale ``solved`` (None when nothing was solved yet, the ``refinements`` allowed in a
    row are used up, or the two lie within 5 % of each other)."""
    if solved is None or refined >= refinements or solved <= 1.05 * failed:
        return None
    return math.sqrt(solved * failed)


def synthesised_muscle_torques(run, names) -> np.ndarray:
    """The synthesis's torques of the named hinges (samples x len(names))."""
    return run.samples_tau[:, [HINGES.index(n) for n in names]]
