"""Timings of the push-off program optimisation (drakesynth.optimize).

    python benchmarks/bench_optimize_push_off.py [--solvers slsqp cobyqa] [--max-evaluations 30]

Baseline, measured in the same run: ONE forward synthesis of the showcase push-off (discrete
plant, 1 ms). Prints the synthesis's wall and CPU time at 1 ms and at the reduced problem's
3 ms, then for each solver on the reduced problem (drakesynth.optimize.push_off_study): status,
iterations, syntheses, wall and CPU time (also as multiples of one synthesis), H_back error,
and peak torque ratio start -> solution. CPU time is reported because the machine is shared:
wall time grows with the load, CPU time much less.
"""

from __future__ import annotations

import argparse
import time

from drakesynth.optimize.program_solvers import solve
from drakesynth.optimize.push_off_study import REDUCED_INTEGRATION, reduced_problem


def timed(fn, *args, **kwargs):
    wall, cpu = time.perf_counter(), time.process_time()
    out = fn(*args, **kwargs)
    return out, time.perf_counter() - wall, time.process_time() - cpu


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--solvers", nargs="+", default=["slsqp", "cobyqa", "snopt"])
    parser.add_argument("--max-evaluations", type=int, default=30)
    args = parser.parse_args(argv)
    from drakesynth.optimize.push_off_problem import synthesise_push_off
    from drakesynth.phases.support import Integration, PushOffConfig

    _, wall_1, cpu_1 = timed(synthesise_push_off, PushOffConfig())
    print(f"baseline: one push-off synthesis (default integration): wall {wall_1:.2f} s, "
          f"CPU {cpu_1:.2f} s")  # fmt: skip
    reduced = PushOffConfig(integration=Integration(**REDUCED_INTEGRATION))
    _, wall_3, cpu_3 = timed(synthesise_push_off, reduced)
    print(f"one synthesis of the reduced problem: wall {wall_3:.2f} s"
          f" ({wall_3 / wall_1:.2f} x), CPU {cpu_3:.2f} s ({cpu_3 / cpu_1:.2f} x)")  # fmt: skip
    for solver in args.solvers:
        problem = reduced_problem()
        res, wall, cpu = timed(solve, problem, solver=solver, max_evaluations=args.max_evaluations)
        err = res.goal_errors.get("H_back")
        print(
            f"{solver}: {res.status}; target reached {res.target_reached}; "
            f"{res.iterations} iterations, {res.evaluations} syntheses "
            f"({res.failures} failed); wall {wall:.1f} s ({wall / wall_1:.1f} x baseline), "
            f"CPU {cpu:.1f} s ({cpu / cpu_1:.1f} x); H_back error "
            f"{'n/a' if err is None else f'{100 * err:+.2f} %'}; peak ratio "
            f"{res.start_cost:.3f} -> {res.cost if res.cost is None else round(res.cost, 3)}"
        )


if __name__ == "__main__":
    main()
