"""Solvers of a ProgramProblem (drakesynth.optimize.program_problem), one start each.

- ``"slsqp"``: scipy's SLSQP. Its line search asks for values only, so a line-search point
  costs one synthesis and a gradient n more (forward differences): the cheapest per
  iteration when one synthesis costs seconds.
- ``"snopt"`` / ``"ipopt"``: Drake's MathematicalProgram with the synthesis as a user
  function (goal and epigraph constraints, named so that Drake lists the violated ones).
  Drake evaluates user functions with AutoDiffXd at every point, so every point costs the
  n + 1 syntheses of a forward-difference gradient (cached: a point is never synthesised twice).
- ``"cobyqa"``: scipy's derivative-free COBYQA, one synthesis per point, for a peak cost that
  is not smooth; the result is the best point synthesised (it may end on a trial point).

Measured on the reduced push-off (benchmarks/bench_optimize_push_off.py, budget 16 syntheses,
shared machine): SLSQP reached H_back to -0.20 % and lowered the peak ratio 5.224 -> 4.227
(17 syntheses, 58.8 s CPU); SNOPT reached it to -0.80 % but only 5.224 -> 5.218 with the same
budget (17 syntheses, 58.5 s CPU): SNOPT spends every point on a full gradient. SLSQP is the
default. COBYQA's first model spends 2 n + 1 points: on the reduced problem SLSQP 5.79 -> 4.12,
COBYQA 5.79 -> 5.31 (16 syntheses each); on the showcase's 14 parameters from the packaged
file, where SLSQP stopped at once, COBYQA 5.80 -> 3.87 in 200 (studies.push_off_programs).

Decision vector (scaled): z = (u, s) for the peak cost (minimise s, s >= r_j(u)), z = u for
the effort cost. drakesynth.optimize.multi_start maps :func:`solve` over start points with
any mapper (builtin map, an executor's map, a Dask client's), so it can be handed to a sweep.
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass, field

import numpy as np

from drakesynth.optimize.program_problem import BudgetExhausted, Evaluator, ProgramProblem

SOLVERS = ("slsqp", "cobyqa", "snopt", "ipopt")


@dataclass
class SolveResult:
    solver: str
    status: str
    success: bool  # the solver converged and every goal is met
    target_reached: bool
    iterations: int
    evaluations: int  # syntheses run
    wall_time: float
    values: dict  # parameter name -> value at the solution
    start_values: dict
    cost: float | None
    start_cost: float | None
    goal_errors: dict  # goal name -> relative error at the solution
    violated: list  # names of the goals (or "synthesis failed") not met
    peaks: dict  # joint -> peak torque ratio at the solution
    start_peaks: dict
    history: list = field(default_factory=list)
    failures: int = 0
    u: np.ndarray | None = None
    start_motion: object = None  # the forward model's result at the start and at the solution
    motion: object = None


def default_iterations(solver: str, max_evaluations: int) -> int:
    """The solver's iteration limit when none is given: 20 for the derivative-based solvers
    (each iteration costs n + 1 syntheses of finite differences); for COBYQA, whose iterations
    are single syntheses, the synthesis budget ``max_evaluations`` itself."""
    return int(max_evaluations) if solver == "cobyqa" else 20


def solve(problem: ProgramProblem, u0=None, solver="slsqp", max_iterations=30, tol=1e-4,
          fd_step=0.2, max_evaluations=10**9, cost_scale=0.2,
          progress=None) -> SolveResult:  # fmt: skip
    """Solves ``problem`` from the scaled start ``u0`` (default 0 = the problem's start).

    ``fd_step``: forward-difference step in scaled units (0.2 = a fifth of each parameter's
    scale; measured on the reduced push-off at 3 ms: with 0.05, i.e. 1 ms of contact time,
    the take-off sampling made dH/d(contact_time) about 7 x smaller than its secant over
    the first 11 ms step and the first SLSQP step ran to the bounds; with 0.2 the first
    iterate met the goal). ``cost_scale`` multiplies
    the objective, so that the first quasi-Newton steps (unit Hessian in the scaled
    variables) ask for a cost decrease of about cost_scale rather than 1.
    """
    if solver not in SOLVERS:
        raise ValueError(f"solver must be one of {list(SOLVERS)}, got {solver!r}")
    ev = Evaluator(problem, fd_step, progress, max_evaluations + 1)
    ev.cost_scale = cost_scale
    u0 = np.zeros(len(problem.parameters)) if u0 is None else np.asarray(u0, float)
    lo, hi = problem.bounds_u()
    u0 = np.clip(u0, lo, hi)
    start = time.perf_counter()
    first = ev.outcome(u0)
    ev.record_iterate(u0)
    peak = problem.cost == "peak"
    s0 = max(first.soft_peaks.values()) if (peak and first.ok) else problem.penalty
    z0 = np.append(u0, s0) if peak else u0
    run = {"slsqp": _slsqp, "cobyqa": _cobyqa}.get(solver, _drake)
    try:
        z, status, converged, iterations = run(ev, z0, solver, max_iterations, tol)
        u = z[:-1] if peak else z
        if solver == "cobyqa":  # it may end on a trial point: the best point it synthesised
            u = ev.best_iterate()["u"]
        if not ev.outcome(u).ok:  # the solver stopped on a failed synthesis
            u, converged = ev.best_iterate()["u"], False
            status += " (its last point failed to synthesise: the best iterate is kept)"
        ev.record_iterate(u)
    except (BudgetExhausted, RuntimeError):
        if not ev.exhausted:  # Drake re-raises a callback's exception as a RuntimeError
            raise
        u, status, converged = ev.best_iterate()["u"], "evaluation budget exhausted", False
        iterations = len(ev.history) - 1
    return _result(ev, solver, status, converged, iterations, u, u0, time.perf_counter() - start)


def _split(ev: Evaluator, z):
    """(u, s, constraint rows >= 0) at z."""
    peak = ev.problem.cost == "peak"
    u, s = (z[:-1], z[-1]) if peak else (z, 0.0)
    c = ev.constraints(u)
    n_goal = 2 * len(ev.problem.goals)
    c[n_goal:] += s
    return u, s, c


def _rows_jacobian(ev: Evaluator, z) -> np.ndarray:
    peak = ev.problem.cost == "peak"
    u = z[:-1] if peak else z
    J = ev.jacobian(ev.constraints, u)
    if peak:
        col = np.zeros((J.shape[0], 1))
        col[2 * len(ev.problem.goals) :] = 1.0
        J = np.hstack([J, col])
    return J


def _objective(ev: Evaluator, z) -> float:
    value = float(z[-1]) if ev.problem.cost == "peak" else ev.objective(z)
    return ev.cost_scale * value


def _objective_gradient(ev: Evaluator, z) -> np.ndarray:
    if ev.problem.cost == "peak":
        g = np.zeros(z.size)
        g[-1] = 1.0
    else:
        g = ev.jacobian(ev.objective, z)[0]
    return ev.cost_scale * g


def _bounds_z(ev: Evaluator, n_z: int):
    lo, hi = ev.problem.bounds_u()
    if n_z > lo.size:
        lo, hi = np.append(lo, 0.0), np.append(hi, 10.0 * ev.problem.penalty)
    return lo, hi


def _slsqp(ev, z0, solver, max_iterations, tol):
    from scipy.optimize import minimize

    lo, hi = _bounds_z(ev, z0.size)
    peak = ev.problem.cost == "peak"
    res = minimize(
        lambda z: _objective(ev, z), z0, jac=lambda z: _objective_gradient(ev, z),
        method="SLSQP", bounds=list(zip(lo, hi, strict=True)),
        constraints=[dict(type="ineq", fun=lambda z: _split(ev, z)[2],
                          jac=lambda z: _rows_jacobian(ev, z))],
        options=dict(maxiter=max_iterations, ftol=tol),
        callback=lambda z: ev.record_iterate(z[:-1] if peak else z),
    )  # fmt: skip
    return res.x, f"{res.status}: {res.message}", bool(res.success), int(res.nit)


def _cobyqa(ev, z0, solver, max_iterations, tol, radius=0.5):
    """COBYQA on z: first trust region ``radius`` (scaled units), last ``tol``; at most
    ``max_iterations`` after its first model's 2 n + 1 points (and the Evaluator's budget)."""
    from scipy.optimize import Bounds, NonlinearConstraint, minimize

    (lo, hi), peak, seen = _bounds_z(ev, z0.size), ev.problem.cost == "peak", set()

    def objective(z):
        u = z[:-1] if peak else z
        key = tuple(np.round(u, 12))
        if key not in seen:  # every new synthesis is an iterate (best kept on a budget stop)
            seen.add(key)
            ev.record_iterate(u)
        return _objective(ev, z)

    res = minimize(
        objective, np.clip(z0, lo, hi), method="COBYQA", bounds=Bounds(lo, hi),
        constraints=[NonlinearConstraint(lambda z: _split(ev, z)[2], 0.0, np.inf)],
        options=dict(maxiter=max_iterations, initial_tr_radius=radius, final_tr_radius=tol),
    )  # fmt: skip
    return res.x, f"{res.status}: {res.message}", bool(res.success), int(res.nit)


def _drake(ev, z0, solver, max_iterations, tol):
    from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff
    from pydrake.solvers import IpoptSolver, MathematicalProgram, SnoptSolver, SolverOptions

    prog = MathematicalProgram()
    z = prog.NewContinuousVariables(z0.size, "z")
    lo, hi = _bounds_z(ev, z0.size)
    prog.AddBoundingBoxConstraint(lo, hi, z)
    names = [f"goal {g.name} {side}" for g in ev.problem.goals for side in ("below", "above")]
    names += [f"peak ratio {j}" for j in ev.problem.joints] if ev.problem.cost == "peak" else []

    def rows(zz, k):
        if zz.dtype != object:  # values only (IPOPT asks for them apart)
            return _split(ev, np.asarray(zz, float))[2][k : k + 1]
        value = ExtractValue(zz).ravel()
        c, J = _split(ev, value)[2][k], _rows_jacobian(ev, value)[k]
        return InitializeAutoDiff(np.array([c]), J[None, :] @ ExtractGradient(zz)).ravel()

    for k, name in enumerate(names):
        prog.AddConstraint(functools.partial(rows, k=k), [0.0], [np.inf], z, description=name)
    if ev.problem.cost == "peak":
        prog.AddLinearCost(ev.cost_scale * np.eye(z0.size)[-1], 0.0, z)
    else:

        def cost(zz):
            if zz.dtype != object:
                return _objective(ev, np.asarray(zz, float))
            value = ExtractValue(zz).ravel()
            g = _objective_gradient(ev, value)
            out = InitializeAutoDiff(
                np.array([_objective(ev, value)]), g[None, :] @ ExtractGradient(zz)
            )
            return out.ravel()[0]

        prog.AddCost(cost, z)
    options = SolverOptions()
    iterations = []
    if solver == "snopt":
        engine = SnoptSolver()
        for key, val in (
            ("Major iterations limit", max_iterations),
            ("Major optimality tolerance", tol),
            ("Major feasibility tolerance", tol),
        ):
            options.SetOption(engine.solver_id(), key, val)  # fmt: skip
    else:
        engine = IpoptSolver()
        for key, val in (("max_iter", max_iterations), ("tol", tol), ("print_level", 0)):
            options.SetOption(engine.solver_id(), key, val)
    peak = ev.problem.cost == "peak"

    def visit(zz):
        iterations.append(1)
        ev.record_iterate(zz[:-1] if peak else zz)

    prog.AddVisualizationCallback(visit, z)
    result = engine.Solve(prog, z0, options)
    zs = result.GetSolution(z)
    status = str(result.get_solution_result()).split(".")[-1]
    if solver == "snopt":
        status += f" (SNOPT info {result.get_solver_details().info})"
    if not result.is_success():
        names = result.GetInfeasibleConstraintNames(prog, 1e-6)  # cached points: no synthesis
        status += f"; infeasible: {names}" if names else ""
    n_iter = len(iterations) if iterations else len(ev.history)
    return zs, status, bool(result.is_success()), n_iter


def _result(ev, solver, status, converged, iterations, u, u0, wall) -> SolveResult:
    pb = ev.problem
    out, first = ev.outcome(u), ev.outcome(u0)
    errors = {g.name: g.error(out.goals[g.name]) for g in pb.goals} if out.ok else {}
    violated = [n for g in pb.goals if abs(errors.get(n := g.name, np.inf)) > g.tol * 1.0001]
    if not out.ok:
        violated = [f"synthesis failed: {out.reason}"]
    reached = not violated
    return SolveResult(
        solver=solver, status=status, success=converged and reached, target_reached=reached,
        iterations=iterations, evaluations=ev.evaluations, wall_time=wall,
        values=pb.values(u), start_values=pb.values(u0),
        cost=ev.cost_value(out), start_cost=ev.cost_value(first),
        goal_errors=errors, violated=violated, peaks=dict(out.peaks),
        start_peaks=dict(first.peaks), history=ev.history, failures=len(ev.failures), u=u,
        start_motion=first.result, motion=out.result,
    )  # fmt: skip
