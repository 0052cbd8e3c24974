"""The push-off trajectory optimisation as a study: warm start, continuation, check, results.

From a touchdown (CoM velocity, central momentum) to the take-off of the packaged flight
(drakesynth.studies.flight_programs: the state its programs were optimised from), least peak
torque ratio: the eq. (8) synthesis of the packaged push-off from that touchdown is the first
guess (drakesynth.optimize.support_guess); the torque bound is lowered stage by stage, each
solution the next stage's guess, until a stage fails; every solved stage's programs are
synthesised on the rigid floor (drakesynth.optimize.support_synthesis) and compared.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from drakesynth.errors import StudyError
from drakesynth.optimize.flight_goal import FlightInfeasible, violation_summary
from drakesynth.optimize.flight_guess import Guess
from drakesynth.optimize.support_checks import support_checks
from drakesynth.optimize.support_guess import guess_from_push_off, pinned
from drakesynth.optimize.support_ocp import SupportGoal, SupportOcp, SupportOcpConfig
from drakesynth.optimize.support_synthesis import agreement, synthesise

DEFAULT_SCALES = (5.0, 3.0, 2.0, 1.5, 1.25, 1.0)
TRACK_SCALE = 100.0  # x the torque maxima: the feasible start's bound (effectively none)


@dataclass
class Stage:
    """One solve of the study: its torque scale, solver status, cost ("track" or the
    continuation's), and for a solved one the checks (support_checks), the agreement of the
    synthesis of its programs (support_synthesis.agreement) and both objects."""

    scale: float
    status: str
    cost: str = "peak"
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
                     scales=DEFAULT_SCALES, check=True, progress=print) -> list[Stage]:  # fmt: skip
    """A feasible start (the motion nearest the guess's hinges that meets every constraint,
    torques bounded at TRACK_SCALE x), then the continuation down ``scales`` (module doc); a
    stage that fails ends it. Returns every stage tried, solved ones with their solution,
    checks and (``check``) synthesis; the feasible start is not checked."""
    stages = []
    for scale, cost in [(TRACK_SCALE, "track")] + [(s, config.cost) for s in scales]:
        what = "nearest feasible motion" if cost == "track" else f"least {cost}"
        progress(f"support optimisation, {what} at {scale:g} x the torque maxima, "
                 f"{config.knots} knots ...")  # fmt: skip
        stage_config = dataclasses.replace(config, torque_scale=scale, cost=cost)
        ocp = SupportOcp(plants, goal, stage_config, guess, lam)
        try:
            sol = ocp.solve(progress=progress)
        except FlightInfeasible as err:
            why = f"{err.status}; violated: {violation_summary(err.names)}"
            progress(f"  {scale:g} x: no motion found ({why[:300]})")
            stages.append(Stage(scale, why, cost))
            break
        stage = Stage(scale, sol.status, cost, sol.iterations or None, sol.wall_time,
                      support_checks(plants, sol, ocp.p_WP), solution=sol)  # fmt: skip
        progress(f"  solved in {sol.iterations} iterations, {sol.wall_time:.0f} s: peak "
                 f"{max(stage.checks['peak_torque_ratio'].values()):.2f} x")  # fmt: skip
        if check and cost != "track":
            try:
                stage.synthesis = synthesise(plants, sol, goal.contact_point, goal.mu)
            except StudyError as err:  # the stage's solution is kept, the failure reported
                stage.agreement = {"synthesis_failed": str(err).splitlines()[0]}
                progress(f"  synthesis of its programs failed: {stage.agreement}")
                stages.append(stage)
                guess, lam = solution_guess(sol)
                continue
            stage.agreement = agreement(plants, sol, ocp.p_WP, stage.synthesis)
            a = stage.agreement
            ct, H, peak = a["contact_time_s"], a["H_takeoff"], a["peak_torque_ratio"]
            progress(f"  synthesis of its programs: take-off after {ct[1]:.3f} s (optimised "
                     f"{ct[0]:.3f}), H {H[1]:.1f} ({H[0]:.1f}), peak {peak[1]:.2f} x")  # fmt: skip
        stages.append(stage)
        guess, lam = solution_guess(sol)
    return stages


def best_stage(stages) -> Stage | None:
    """The solved stage at the lowest torque scale (the feasible start excluded)."""
    solved = [s for s in stages if s.solution is not None and s.cost != "track"]
    return min(solved, key=lambda s: s.scale) if solved else None


def stage_json(stage: Stage) -> dict:
    """The stage as JSON data (without its solution and synthesis objects)."""
    out = {k: v for k, v in dataclasses.asdict(stage).items()
           if k not in ("solution", "synthesis")}  # fmt: skip
    if out["checks"]:
        out["checks"] = {k: v for k, v in out["checks"].items() if k != "H_back"}
    return out


def finite(value) -> bool:
    """True when every number in a nested dict/list is finite."""
    if isinstance(value, dict):
        return all(finite(v) for v in value.values())
    if isinstance(value, list | tuple):
        return all(finite(v) for v in value)
    return not isinstance(value, float) or math.isfinite(value)
