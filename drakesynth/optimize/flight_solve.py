"""Solving the flight program: the solver run, its log history and the constraint violation."""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np
from pydrake.solvers import CommonSolverOption, IpoptSolver, SnoptSolver, SolverOptions

from drakesynth.optimize.flight_goal import FlightInfeasible, FlightSolution

__all__ = ["FlightOcpSolve", "max_violation", "parse_history"]


class FlightOcpSolve:
    """The solve steps of :class:`drakesynth.optimize.flight_ocp.FlightOcp`."""

    def empty_constraints(self) -> list[str]:
        """Names of bound and linear constraints whose lower bound exceeds the upper (a goal
        outside the joint ranges, a duration window inverted): infeasible before any solve."""
        names = []
        for binding in self.prog.bounding_box_constraints() + self.prog.linear_constraints():
            e = binding.evaluator()
            if np.any(e.lower_bound() > e.upper_bound()):
                names.append(e.get_description())
        return names

    def solve(self, progress=print) -> FlightSolution:
        config, prog = self.config, self.prog
        empty = self.empty_constraints()
        if empty:
            raise FlightInfeasible("empty bounds, not solved", empty)
        start = time.perf_counter()
        evals = [0, start]

        def tick(_):
            evals[0] += 1
            now = time.perf_counter()
            if progress and now - evals[1] > 2.0:
                evals[1] = now
                progress(f"  ... {evals[0]} evaluations, {now - start:.0f} s")

        prog.AddVisualizationCallback(tick, [self.T])
        options = SolverOptions()
        with tempfile.TemporaryDirectory() as tmp:
            # the solver writes its log while it runs: to log_file if given (to follow a long
            # solve), else to a temporary file read back for the history
            log = Path(config.log_file) if config.log_file else Path(tmp) / "solver.out"
            log.unlink(missing_ok=True)  # SNOPT appends: one solve per file, one history
            if config.solver == "snopt":
                solver = SnoptSolver()
                for key, value in (
                    ("Major feasibility tolerance", config.tolerance),
                    ("Major optimality tolerance", config.optimality),
                    ("Major iterations limit", config.max_iterations),
                    ("Iterations limit", 1000000),
                    ("Superbasics limit", prog.num_vars() + 1),
                    ("Scale option", 0),
                    *config.solver_options.items(),
                ):
                    options.SetOption(solver.solver_id(), key, value)
                # SNOPT's own "Print file" key leaves the file empty through Drake (measured);
                # the common option names the file SNOPT's major iterations are written to
                options.SetOption(CommonSolverOption.kPrintFileName, str(log))
            else:
                solver = IpoptSolver()
                for key, value in (
                    ("tol", config.optimality),
                    ("constr_viol_tol", config.tolerance),
                    ("max_iter", config.max_iterations),
                    ("output_file", str(log)),
                    ("print_level", 0),
                    ("file_print_level", 5),
                    *config.solver_options.items(),
                ):
                    options.SetOption(solver.solver_id(), key, value)
            result = solver.Solve(prog, prog.GetInitialGuess(prog.decision_variables()), options)
            text = log.read_text() if log.exists() else ""
            history = parse_history(text, config.solver)
        wall = time.perf_counter() - start
        status = result.get_solution_result().name
        if not result.is_success():
            raise FlightInfeasible(
                status, list(result.GetInfeasibleConstraintNames(prog, config.tolerance * 10))
            )
        x = result.GetSolution(prog.decision_variables())
        N = config.knots
        T = result.GetSolution(self.T)
        lam, lam_c = np.zeros((N, 2)), np.zeros((N - 1, 2))
        if len(self.grip_knots):
            gk = list(self.grip_knots)
            lam[gk] = result.GetSolution(self.lam)
            lam_c[gk[:-1]] = result.GetSolution(self.lam_c)
        return FlightSolution(
            t=self.guess.t[0] + np.linspace(0.0, T, N),
            q=result.GetSolution(self.q),
            v=result.GetSolution(self.v),
            a=result.GetSolution(self.a),
            u=result.GetSolution(self.u),
            lam=lam,
            lam_c=lam_c,
            status=status,
            iterations=len(history),
            wall_time=wall,
            cost=float(result.get_optimal_cost()) / config.cost_weight,
            violation=max_violation(prog, x),
            history=history,
            grip_pair=self.pair,
        )


def max_violation(prog, x) -> float:
    """Largest violation of any constraint row at x (rows as the program scales them)."""
    worst = 0.0
    for binding in prog.GetAllConstraints():
        value = prog.EvalBinding(binding, x)
        e = binding.evaluator()
        worst = max(
            worst,
            float(
                np.max(np.maximum(e.lower_bound() - value, value - e.upper_bound()), initial=0.0)
            ),
        )
    return worst


def parse_history(text: str, solver: str) -> list[float]:
    """Merit function (SNOPT) or objective (IPOPT) per major iteration, from the solver's log."""
    out = []
    for line in text.splitlines():
        tokens = line.split()
        try:
            if (
                solver == "snopt"
                and len(tokens) >= 6
                and tokens[0].isdigit()
                and tokens[1].isdigit()
            ):
                floats = [t for t in tokens[2:] if "E" in t and "." in t]
                if floats:
                    out.append(float(floats[-1].rstrip("_")))
            elif solver == "ipopt" and len(tokens) >= 9 and tokens[0].rstrip("r").isdigit():
                out.append(float(tokens[1]))
        except ValueError:
            continue
    return out
