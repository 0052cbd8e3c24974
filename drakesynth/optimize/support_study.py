"""The push-off trajectory optimisation as a study: warm start, continuation, check, results.

From a touchdown (CoM velocity, central momentum) to the take-off of the packaged flight
(drakesynth.studies.flight_programs: the state its programs were optimised from), least peak
torque ratio: the eq. (8) synthesis of the packaged push-off from that touchdown is the first
guess (drakesynth.optimize.support_guess); the torque bound is lowered stage by stage, each
solution the next stage's guess (a failed stage retried after the geometric mean of its scale
and the last solved); every solved stage's programs are synthesised on the rigid floor
(drakesynth.optimize.support_synthesis) and compared.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from drakesynth.errors import StudyError
from drakesynth.optimize.flight_goal import FlightInfeasible, violation_summary
from drakesynth.optimize.flight_guess import Guess
from drakesynth.optimize.flight_study import refined_scale
from drakesynth.optimize.support_checks import support_checks
from drakesynth.optimize.support_guess import guess_from_push_off, pinned
from drakesynth.optimize.support_ocp import SupportGoal, SupportOcp, SupportOcpConfig
from drakesynth.optimize.support_synthesis import agreement, synthesise

# steps of at most a fifth below 3 x: on 21 knots 3 -> 2.5 -> 2.2 solved in 15 s each where
# 3 -> 2 crept for 170 iterations (measured)
DEFAULT_SCALES = (5.0, 3.0, 2.5, 2.2, 2.0, 1.75, 1.5, 1.25, 1.0)
TRACK_SCALE = 100.0  # x the torque maxima: the feasible start's bound (effectively none)
TRACK_ITERATIONS = 1000  # the feasible start took 306 and 407 on 13 and 21 knots (measured)
# the synthesis agrees (``agrees``): take-off within 5 ms, H within 1 kg m^2/s, peak torque
# ratio within 1.1 x the optimisation's (as the flight's syntheses, README)
AGREE_CONTACT_S, AGREE_H, AGREE_TORQUE = 0.005, 1.0, 1.1


@dataclass
class Stage:
    """One solve of the study: its torque scale, solver status, cost ("track" or the
    continuation's), and for a solved one the checks (support_checks), the agreement of the
    synthesis of its programs (support_synthesis.agreement) and both objects."""

    scale: float
    status: str
    cost: str = "peak"
    knots: int = 0
    iterations: int | None = None
    wall_time_s: float = 0.0
    checks: dict | None = None  # support_checks of the solution
    agreement: dict | None = None  # support_synthesis.agreement: [optimisation, synthesis] pairs
    solution: object = None  # FlightSolution (not written to JSON)
    synthesis: object = None  # RigidSupportRun


def touchdown_guess(plants, v_cm, H_back, contact_point="metatarsal_medial", height=0.0,
                    progress=print):  # fmt: skip
    """(Guess, force samples) from the packaged push-off synthesised from this touchdown."""
    from drakesynth.phases.push_off import run_push_off
    from drakesynth.studies.push_off_programs import push_off_config

    config = dataclasses.replace(push_off_config(), v_cm=tuple(v_cm), H_back=float(H_back))
    progress(f"synthesising the packaged push-off from touchdown v = {tuple(v_cm)} m/s, "
             f"H = {H_back} kg m^2/s (the first guess) ...")  # fmt: skip
    run = run_push_off(config)
    if not run.summary.get("took_off"):
        raise StudyError("the packaged push-off does not take off from this touchdown; "
                         "give a touchdown nearer the default (--vx, --vz, --H)")  # fmt: skip
    guess, lam = guess_from_push_off(plants, run.record, run.takeoff_time)
    return pinned(plants, guess, contact_point, height), lam


def platform_mu() -> float:
    """The platform model's friction coefficient, read back from the parsed model."""
    from drakesynth.model.plant import make_plant
    from drakesynth.phases.platform_contact import platform_properties

    setup = make_plant()
    return platform_properties(setup.plant, setup.scene_graph, setup.platform).mu


def flight_takeoff(plants):
    """The packaged flight's take-off state on the welded plant."""
    from drakesynth.studies.flight_programs import read_programs

    return plants.to_flight(read_programs()[1])


def solution_guess(sol) -> tuple[Guess, np.ndarray]:
    """A solution as the next stage's (Guess, force samples [N])."""
    return Guess(sol.t - sol.t[0], sol.q, sol.v, sol.a, sol.u), sol.lam


def optimise_support(plants, goal: SupportGoal, config: SupportOcpConfig, guess, lam,
                     scales=DEFAULT_SCALES, check=True, progress=print, refinements=2,
                     fine_knots=()) -> list[Stage]:  # fmt: skip
    """A feasible start (the motion nearest the guess's hinges that meets every constraint,
    torques bounded at TRACK_SCALE x), then the continuation down ``scales`` (module doc) on
    ``config.knots``. With ``fine_knots``, each grid but the last ends at its first stage
    whose synthesis agrees (coarse grids only warm-start the next: on 13 and 21 knots the
    syntheses of the lower scales peaked at 4-7 x their bound, measured) and the next grid
    starts from it (if none agrees, from the highest scale solved), resuming the ladder below
    its scale; the last grid runs the ladder out. Returns every stage tried, solved ones with
    their solution, checks and (``check``) synthesis; the feasible start is not checked."""
    grids = [config.knots, *(fine_knots or ())]
    ladder = [(TRACK_SCALE, "track")] + [(s, config.cost) for s in scales]
    stages = grid = continuation(plants, goal, config, guess, lam, ladder, check, progress,
                                 refinements, stop_on_agreement=len(grids) > 1)  # fmt: skip
    for i, knots in enumerate(grids[1:], start=2):
        solved = solved_stages(grid)
        start = max([s for s in solved if agrees(s)] or solved, key=lambda s: s.scale,
                    default=None)  # fmt: skip
        if start is None:
            break
        fine = dataclasses.replace(config, knots=int(knots))
        ladder = [(start.scale, config.cost)] + [(s, config.cost) for s in scales
                                                 if s < start.scale]  # fmt: skip
        guess, lam = solution_guess(start.solution)
        grid = continuation(plants, goal, fine, guess, lam, ladder, check, progress,
                            refinements, stop_on_agreement=i < len(grids))  # fmt: skip
        stages = stages + grid
    return stages


def continuation(plants, goal, config, guess, lam, ladder, check, progress, refinements,
                 stop_on_agreement=False):  # fmt: skip
    """The stages of ``ladder`` ((scale, cost) pairs) on ``config.knots``, each solution the
    next one's guess: a stage that fails is retried after one at the geometric mean of its
    scale and the last one solved, up to ``refinements`` in a row (flight_study.refined_scale),
    else it ends the path; with ``stop_on_agreement`` the first stage whose synthesis agrees
    (``agrees``) ends it too."""
    stages, last, refined, queue = [], None, 0, list(ladder)
    while queue:
        scale, cost = queue.pop(0)
        what = "nearest feasible motion" if cost == "track" else f"least {cost}"
        progress(f"support optimisation, {what} at {scale:.3g} x the torque maxima, "
                 f"{config.knots} knots ...")  # fmt: skip
        iterations = max(config.max_iterations, TRACK_ITERATIONS if cost == "track" else 0)
        stage_config = dataclasses.replace(config, torque_scale=scale, cost=cost,
                                           max_iterations=iterations)  # fmt: skip
        ocp = SupportOcp(plants, goal, stage_config, guess, lam)
        try:
            sol = ocp.solve(progress=progress)
        except FlightInfeasible as err:
            why = f"{err.status}; violated: {violation_summary(err.names)}"
            progress(f"  {scale:.3g} x: no motion found ({why[:300]})")
            stages.append(Stage(scale, why, cost, knots=config.knots))
            between = refined_scale(last, scale, refined, refinements)
            if cost == "track" or between is None:
                break
            refined += 1
            queue[:0] = [(between, cost), (scale, cost)]
            continue
        last, refined = scale, 0
        stage = Stage(scale, sol.status, cost, config.knots, sol.iterations or None,
                      sol.wall_time, support_checks(plants, sol, ocp.p_WP),
                      solution=sol)  # fmt: skip
        progress(f"  solved in {sol.iterations} iterations, {sol.wall_time:.0f} s: peak "
                 f"{max(stage.checks['peak_torque_ratio'].values()):.2f} x")  # fmt: skip
        if check and cost != "track":
            check_stage(plants, goal, ocp, stage, progress)
        stages.append(stage)
        guess, lam = solution_guess(sol)
        if stop_on_agreement and agrees(stage):
            break
    return stages


def check_stage(plants, goal, ocp, stage: Stage, progress=print) -> None:
    """Synthesises the stage's programs on the rigid floor and sets ``stage.synthesis`` and
    ``stage.agreement`` (a synthesis that fails is reported there, the stage kept)."""
    try:
        stage.synthesis = synthesise(plants, stage.solution, goal.contact_point, goal.mu)
    except StudyError as err:
        stage.agreement = {"synthesis_failed": str(err).splitlines()[0]}
        progress(f"  synthesis of its programs failed: {stage.agreement}")
        return
    stage.agreement = a = agreement(plants, stage.solution, ocp.p_WP, stage.synthesis)
    ct, H, peak = a["contact_time_s"], a["H_takeoff"], a["peak_torque_ratio"]
    progress(f"  synthesis of its programs: take-off after {ct[1]:.3f} s (optimised "
             f"{ct[0]:.3f}), H {H[1]:.1f} ({H[0]:.1f}), peak {peak[1]:.2f} x")  # fmt: skip


def agrees(stage: Stage, torques: bool = False) -> bool:
    """The synthesis of the stage's programs took off within AGREE_CONTACT_S of the
    optimisation with H within AGREE_H (the transcription did not carry the solution); with
    ``torques``, its peak torque ratio also within AGREE_TORQUE of the optimisation's (the
    torques between the knots: on 21 knots at 2 x the synthesis took off with the
    optimisation but peaked at 6.43 x, measured)."""
    a = stage.agreement
    if not a or "synthesis_failed" in a:
        return False
    (ct0, ct1), (H0, H1) = a["contact_time_s"], a["H_takeoff"]
    if abs(ct1 - ct0) > AGREE_CONTACT_S or abs(H1 - H0) > AGREE_H:
        return False
    return not torques or a["peak_torque_ratio"][1] <= AGREE_TORQUE * a["peak_torque_ratio"][0]


def solved_stages(stages) -> list[Stage]:
    """The stages that solved, the feasible start excluded."""
    return [s for s in stages if s.solution is not None and s.cost != "track"]


def finest_lowest(stages) -> Stage | None:
    """The stage on the finest grid at the lowest torque scale (None for none)."""
    return min(stages, key=lambda s: (-s.knots, s.scale), default=None)


def best_stage(stages, torques: bool = False) -> Stage | None:
    """The solved stage on the finest grid at the lowest torque scale (the feasible start
    excluded), among those whose synthesis agrees (``agrees``) if any was synthesised."""
    solved = solved_stages(stages)
    if any(s.agreement for s in solved):
        solved = [s for s in solved if agrees(s, torques)]
    return finest_lowest(solved)


def reported_stage(stages) -> tuple[Stage | None, bool]:
    """(stage, confirmed): the best stage whose synthesis agrees in its torques too
    (confirmed), else the best that agrees in take-off and momentum, else the solved stage on
    the finest grid at the lowest scale (both unconfirmed)."""
    best = best_stage(stages, torques=True)
    if best is not None:
        return best, agrees(best, torques=True)
    return best_stage(stages) or finest_lowest(solved_stages(stages)), False


def study_problem(vx=-3.81, vz=-0.5, H=49.4, H_falls=False, H_never_rises=False, knots=13,
                  power_limit_w=None, max_iterations=300, match_posture=False, start=None,
                  takeoff_vx=None, contact_time=None, H_rise_tol=0.0,
                  progress=print):  # fmt: skip
    """(plants, goal, config, guess, force guess) of the study from a touchdown (CoM velocity
    [m/s], central momentum [kg m^2/s]) to the packaged flight's take-off; the guess from
    ``start`` (a support_ocp.npz) if given, else the packaged push-off synthesised from the
    touchdown."""
    from drakesynth.optimize.flight_plant import make_flight_plants
    from drakesynth.optimize.support_results import read_start

    plants = make_flight_plants()
    goal = SupportGoal(v_cm_touchdown=(vx, vz), H_touchdown=H, takeoff_state=flight_takeoff(plants),
                       H_falls=H_falls, H_never_rises=H_never_rises, H_rise_tol=H_rise_tol,
                       match_posture=match_posture, takeoff_vx=takeoff_vx,
                       mu=platform_mu())  # fmt: skip
    config = SupportOcpConfig(knots=knots, power_limit_w=power_limit_w,
                              max_iterations=max_iterations)  # fmt: skip
    if contact_time is not None:
        config.duration_bounds = tuple(contact_time)
    if start is not None:
        return plants, goal, config, *read_start(start, plants)
    return plants, goal, config, *touchdown_guess(plants, (vx, vz), H, progress=progress)


def study_summary(goal, config, stages, fine_knots=(), command=None) -> dict:
    """The study's summary JSON: its goal and grids, the reported stage, every stage."""
    best, confirmed = reported_stage(stages)
    return {
        "touchdown": {
            "v_cm": list(goal.v_cm_touchdown),
            "H": goal.H_touchdown,
            "H_falls": goal.H_falls,
            "H_never_rises": goal.H_never_rises,
            "H_rise_tol": goal.H_rise_tol,
        },  # fmt: skip
        "takeoff_vx": None if goal.takeoff_vx is None else list(goal.takeoff_vx),
        "contact_time_bounds_s": list(config.duration_bounds),
        "match_posture": goal.match_posture,
        "knots": config.knots,
        "fine_knots": list(fine_knots),
        "best_knots": None if best is None else best.knots,
        "power_limit_w": config.power_limit_w,
        "best_scale": None if best is None else best.scale,
        "best_confirmed_by_synthesis": confirmed,
        "stages": [stage_json(s) for s in stages],
        "command": command,
    }


def stage_json(stage: Stage) -> dict:
    """The stage as JSON data (without its solution and synthesis objects)."""
    out = {k: v for k, v in dataclasses.asdict(stage).items()
           if k not in ("solution", "synthesis")}  # fmt: skip
    if out["checks"]:
        out["checks"] = {k: v for k, v in out["checks"].items() if k != "H_back"}
    out["synthesis_agrees"] = agrees(stage) if stage.agreement else None
    out["synthesis_agrees_in_torques"] = agrees(stage, True) if stage.agreement else None
    return out


def finite(value) -> bool:
    """True when every number in a nested dict/list is finite."""
    if isinstance(value, dict):
        return all(finite(v) for v in value.values())
    if isinstance(value, list | tuple):
        return all(finite(v) for v in value)
    return not isinstance(value, float) or math.isfinite(value)
