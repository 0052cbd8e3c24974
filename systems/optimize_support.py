"""Push-off trajectory optimisation: the support phase with the platform's force as a decision
variable (METHOD.md section 6; drakesynth.optimize.support_ocp).

    python systems/optimize_support.py --out results/optimize_support
    python systems/optimize_support.py --vx -4.0 --vz -0.6 --H 70 --knots 21 --fine-knots \
        --start results/optimize_support/support_ocp.npz --out results/touchdown_70

From a touchdown (CoM velocity, central angular momentum) to the take-off the packaged flight
starts from, with the balls of the feet on the platform, the force never pulling and within
friction: the least peak torque ratio, down the torque scales of ``--continuation`` (each
solution the next one's guess, the first guess the packaged push-off synthesised from the same
touchdown) on ``--knots``, which ends at its first stage whose synthesis agrees when finer
grids follow (``--fine-knots``): each starts from the last one's and the finest runs the
ladder out. Every solved stage's programs are synthesised by eq. (8) on the rigid floor and
compared. Writes support_ocp.json, .npz, .png/.pdf and synthesis/ into ``--out``
(drakesynth.optimize.support_results), atomically.
"""

from __future__ import annotations

import argparse
import math
import shlex
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

from drakesynth.errors import StudyError, check_out_dir, exit_on_study_error  # noqa: E402
from drakesynth.optimize.support_ocp import SupportOcpConfig  # noqa: E402
from drakesynth.optimize.support_study import (  # noqa: E402
    DEFAULT_SCALES,
    finite,
    optimise_support,
    reported_stage,
    study_problem,
    study_summary,
)


def run(out=None, scales=DEFAULT_SCALES, check=True, progress=print, command=None,
        fine_knots=(), **problem):  # fmt: skip
    """Builds and solves the study; writes it into ``out`` (if given). Returns (stages, summary)."""
    from drakesynth.optimize.support_results import write_support_study

    plants, goal, config, guess, lam = study_problem(progress=progress, **problem)
    stages = optimise_support(plants, goal, config, guess, lam, scales, check, progress,
                              fine_knots=fine_knots)  # fmt: skip
    summary = study_summary(goal, config, stages, fine_knots, command)
    if not finite(summary):
        raise StudyError("the study produced a non-finite number; nothing was written")
    if out is not None:
        best, _ = reported_stage(stages)
        write_support_study(out, plants, summary, best, progress=progress)
    return stages, summary


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("results/optimize_support"))
    parser.add_argument("--vx", type=float, default=-3.81, help="touchdown CoM v_x [m/s]")
    parser.add_argument("--vz", type=float, default=-0.5, help="touchdown CoM v_z [m/s]")
    parser.add_argument("--H", type=float, default=49.4,
                        help="touchdown central momentum, backward + [kg m^2/s]")  # fmt: skip
    parser.add_argument("--H-falls", action="store_true",
                        help="the momentum at take-off no larger than at touchdown")  # fmt: skip
    parser.add_argument("--H-never-rises", action="store_true",
                        help="no knot's momentum above the one before")  # fmt: skip
    parser.add_argument("--H-rise-tol", type=float, default=0.0, metavar="KG_M2_S",
                        help="with --H-never-rises: the rise one interval may have")  # fmt: skip
    parser.add_argument("--takeoff-vx", type=float, nargs=2, default=None, metavar=("LO", "HI"),
                        help="take-off CoM v_x within [LO, HI] m/s instead of the flight's "
                             "(its rotation does not depend on v_x)")  # fmt: skip
    parser.add_argument("--contact-time", type=float, nargs=2,
                        default=list(SupportOcpConfig.duration_bounds),
                        metavar=("LO", "HI"), help="bounds on the contact time [s]")  # fmt: skip
    parser.add_argument("--knots", type=int, default=13, help="the continuation's grid")
    parser.add_argument("--fine-knots", type=int, nargs="*", default=[21, 41], metavar="N",
                        help="finer grids in turn, the best stage solved again on each "
                             "(none: the option alone)")  # fmt: skip
    parser.add_argument("--continuation", type=float, nargs="+", default=list(DEFAULT_SCALES),
                        metavar="SCALE", help="torque scales, largest first")  # fmt: skip
    parser.add_argument("--match-posture", action="store_true",
                        help="take off in the flight's take-off posture and rates too")  # fmt: skip
    parser.add_argument("--start", type=Path, default=None, metavar="NPZ",
                        help="start from a support_ocp.npz written before (e.g. of a nearer "
                             "touchdown) instead of the synthesised push-off")  # fmt: skip
    parser.add_argument("--power-limit", type=float, default=None, metavar="W")
    parser.add_argument("--max-iterations", type=int, default=300,
                        help="SNOPT's major iterations a stage (start: 1000)")  # fmt: skip
    parser.add_argument("--no-check", action="store_true", help="skip the synthesis check")
    args = parser.parse_args(argv)
    check_out_dir(parser, args.out)
    for name in ("vx", "vz", "H"):
        if not math.isfinite(getattr(args, name)):
            parser.error(f"--{name} must be a finite number")
    tvx = args.takeoff_vx
    if tvx is not None and not (all(map(math.isfinite, tvx)) and tvx[0] <= tvx[1]):
        parser.error(f"--takeoff-vx LO HI: finite, LO <= HI (m/s), got {tvx}")
    lo, hi = args.contact_time
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 < lo <= hi):
        parser.error(f"--contact-time LO HI: 0 < LO <= HI seconds, got {args.contact_time}")
    if not (math.isfinite(args.H_rise_tol) and args.H_rise_tol >= 0.0):
        parser.error(f"--H-rise-tol must be >= 0 kg m^2/s, got {args.H_rise_tol}")
    if args.H_rise_tol and not args.H_never_rises:
        parser.error("--H-rise-tol needs --H-never-rises (the rise it tolerates)")
    if args.knots < 5:
        parser.error(f"--knots must be at least 5, got {args.knots}")
    grids = [args.knots, *args.fine_knots]
    if any(b <= a for a, b in zip(grids[:-1], grids[1:], strict=True)):
        parser.error(f"--fine-knots must rise above --knots ({args.knots}), got "
                     f"{args.fine_knots}")  # fmt: skip
    if args.start is not None and not args.start.is_file():
        parser.error(f"--start {args.start}: no such file; give a support_ocp.npz")
    if args.max_iterations < 1:
        parser.error("--max-iterations must be > 0")
    scales = args.continuation
    positive = all(math.isfinite(s) and s > 0 for s in scales)
    if not positive or scales != sorted(scales, reverse=True):
        parser.error("--continuation: positive torque scales, largest first (e.g. 5 3 2 1.5)")
    limit = args.power_limit
    if limit is not None and not (math.isfinite(limit) and limit > 0):
        parser.error(f"--power-limit must be a positive power in W, got {limit}")
    given = sys.argv[1:] if argv is None else argv
    command = "python systems/optimize_support.py " + shlex.join(given)
    try:
        stages, summary = run(args.out, scales, not args.no_check, command=command,
                              fine_knots=args.fine_knots, vx=args.vx,
                              vz=args.vz, H=args.H, H_falls=args.H_falls,
                              H_never_rises=args.H_never_rises, knots=args.knots,
                              H_rise_tol=args.H_rise_tol,
                              power_limit_w=args.power_limit,
                              max_iterations=args.max_iterations,
                              match_posture=args.match_posture, start=args.start,
                              takeoff_vx=None if tvx is None else tuple(tvx),
                              contact_time=(lo, hi))  # fmt: skip
    except StudyError as err:
        exit_on_study_error(err, parser.prog)
    best = summary["best_scale"]
    how = "confirmed" if summary["best_confirmed_by_synthesis"] else "not confirmed"
    found = "none" if best is None else f"{best:g} x ({how} by the synthesis)"
    print(f"lowest torque scale solved: {found}; wrote {args.out}")
    return 0 if best is not None else 1


if __name__ == "__main__":
    sys.exit(main())
