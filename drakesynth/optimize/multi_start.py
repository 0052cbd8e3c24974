"""Multi-start searches of a program problem (METHOD.md section 6), serial or on Dask.

The starts are drawn around the problem's start (``random_starts``, spread 0.5 of each
parameter's scale; one start is the start itself), each solved by
drakesynth.optimize.program_solvers.solve through a map (``multi_start``); ``search`` runs
the push-off's, on drakesynth.sweeps with ``workers`` > 1 or a Dask scheduler address (a
local cluster of processes, or the scheduler's workers). The best is the lowest cost among
those that reached every goal (``best_result``).
"""

from __future__ import annotations

import functools
import time

import numpy as np

from drakesynth.errors import StudyError
from drakesynth.optimize.program_problem import ProgramProblem
from drakesynth.optimize.program_solvers import SolveResult, solve
from drakesynth.optimize.push_off_study import summary_of
from drakesynth.sweeps.runner import dask_map

__all__ = ["best_result", "multi_start", "random_starts", "search"]


def search(
    problem,
    solver="slsqp",
    starts=1,
    workers=1,
    max_iterations=20,
    max_evaluations=200,
    progress=print,
    scheduler=None,
) -> tuple:
    """(best SolveResult, its summary with every start's outcome). Progress is shown for a
    serial search only. StudyError when the best start's programs do not synthesise."""
    begin = time.perf_counter()
    points = random_starts(problem, starts, spread=0.5)
    serial = workers == 1 and not scheduler
    kwargs = dict(solver=solver, max_iterations=max_iterations, max_evaluations=max_evaluations,
                  progress=progress if serial else None)  # fmt: skip
    if serial:
        results = multi_start(problem, points, **kwargs)
    else:

        def mapper(fn, items):
            return dask_map(fn, items, scheduler=scheduler, n_workers=workers)

        results = multi_start(problem, points, mapper=mapper, **kwargs)
    best = best_result(results)
    if best.start_motion is None or best.motion is None:
        raise StudyError(
            "the push-off programs do not synthesise at the start point "
            f"({best.violated[0] if best.violated else 'no motion'}); change the start or bounds"
        )
    extra = dict(
        starts=[dict(u=list(map(float, p)), status=r.status, cost=r.cost, reached=r.target_reached,
                     syntheses=r.evaluations) for p, r in zip(points, results, strict=True)],
        total_wall_time_s=time.perf_counter() - begin,
        synthesis_wall_time_s=best.start_motion[1]["wall_time"],
    )  # fmt: skip
    return best, summary_of(best, problem, extra)


def best_result(results: list[SolveResult]) -> SolveResult:
    """The lowest-cost result among those that reach the target (else the least violating)."""
    reached = [r for r in results if r.target_reached and r.cost is not None]
    if reached:
        return min(reached, key=lambda r: r.cost)
    return min(results, key=lambda r: sum(abs(e) for e in r.goal_errors.values()) or np.inf)


def multi_start(problem: ProgramProblem, starts, mapper=map, **solve_kwargs) -> list:
    """solve(problem, u0) for every scaled start point u0 in ``starts``, through ``mapper``
    (map-like: builtin map, concurrent.futures Executor.map, ...; the problem must then pickle)."""
    return list(mapper(functools.partial(_solve_from, problem, solve_kwargs), list(starts)))


def _solve_from(problem, solve_kwargs, u0):
    return solve(problem, u0, **solve_kwargs)


def random_starts(problem: ProgramProblem, count: int, spread=0.5, seed=0) -> list:
    """The problem's start and ``count - 1`` points drawn uniformly within +-spread (scaled
    units) of it, clipped to the bounds."""
    rng = np.random.default_rng(seed)
    lo, hi = problem.bounds_u()
    n = len(problem.parameters)
    return [np.zeros(n)] + [np.clip(rng.uniform(-spread, spread, n), lo, hi)
                            for _ in range(count - 1)]  # fmt: skip
