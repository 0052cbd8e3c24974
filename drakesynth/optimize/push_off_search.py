"""A multi-start search of a push-off program problem (METHOD.md section 6), serial or on Dask.

The starts are drawn around the problem's start (``random_starts``, spread 0.5 of each
parameter's scale; one start is the start itself), each solved by
drakesynth.optimize.program_solvers; with ``workers`` > 1 or a Dask scheduler address they
run on drakesynth.sweeps (a local cluster of processes, or the scheduler's workers). The best
is the lowest cost among those that reached every take-off goal (``best_result``).
"""

from __future__ import annotations

import time

from drakesynth.errors import StudyError
from drakesynth.optimize.program_solvers import best_result, multi_start, random_starts
from drakesynth.optimize.push_off_study import summary_of
from drakesynth.sweeps.runner import dask_map

__all__ = ["search"]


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
