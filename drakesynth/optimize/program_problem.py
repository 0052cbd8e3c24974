"""Optimisation in the observation space (METHOD.md section 6): the problem and its evaluator.

The decision variables are parameters of the quartic-span programs of a phase (knot values,
knot times, end rates); the forward model is the synthesis, which turns them into a whole
dynamically consistent motion; the goal is a set of observed quantities (a take-off state)
to be met within a relative tolerance, and the cost is on the torques the motion needs.

    minimise    c(p)                                   (peak torque ratio or effort)
    subject to  |g_i(p) - g_i*| <= tol_i * scale_i     (goals, e.g. v_z, H at take-off)
                lower <= p <= upper

The peak torque ratio max_j max_t tau_j(t) / tau_max,j is not smooth: it is written in
epigraph form, min s subject to r_j(p) <= s for every joint j, where r_j is the
Kreisselmeier-Steinhauser soft maximum over the samples of joint j's ratio (an upper bound of
the true peak, above it by at most ln(N) / rho). The solvers (drakesynth.optimize.program_solvers)
see the parameters scaled, u = (p - p_start) / scale, and get forward-difference gradients.

A forward model is any callable ``forward(values: dict[str, float]) -> Outcome``. When it
fails (the synthesis diverges, a program is incompatible, no take-off) it returns, or raises,
and the evaluator turns that into ``Outcome(ok=False, reason=...)``: failed points are
penalised for the solver and reported, never a crash or a NaN in the results.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Parameter:
    """One decision variable: a program parameter with its start value, bounds and scale."""

    name: str
    start: float
    lower: float
    upper: float
    scale: float  # a typical change [unit of the parameter]; the solver moves u = dp / scale

    def __post_init__(self):
        if not (self.lower <= self.start <= self.upper and self.scale > 0):
            raise ValueError(
                f"parameter {self.name!r}: need lower <= start <= upper and scale > 0, got "
                f"{self.lower} <= {self.start} <= {self.upper}, scale {self.scale}"
            )


@dataclass(frozen=True)
class Goal:
    """An observed quantity to meet: |value - target| <= tol * scale (scale: |target| if 0)."""

    name: str
    target: float
    tol: float = 0.005
    scale: float = 0.0

    @property
    def width(self) -> float:
        return self.tol * (self.scale or max(abs(self.target), 1e-9))

    def error(self, value: float) -> float:
        """Relative error (value - target) / scale."""
        return (value - self.target) / (self.scale or max(abs(self.target), 1e-9))


@dataclass
class Outcome:
    """What the forward model observed: goal quantities, per-joint cost terms, diagnostics."""

    ok: bool
    goals: dict = field(default_factory=dict)  # goal name -> observed value
    soft_peaks: dict = field(default_factory=dict)  # joint -> soft maximum of the torque ratio
    peaks: dict = field(default_factory=dict)  # joint -> true peak torque ratio
    effort: float = 0.0  # mean over time of sum_j (tau_j / tau_max,j)^2
    reason: str = ""
    wall_time: float = 0.0
    result: object = None  # the forward model's own result (e.g. the synthesised motion)


def soft_peak(r: np.ndarray, rho: float) -> float:
    """Kreisselmeier-Steinhauser soft maximum of the samples r: max(r) <= ks <= max + ln N / rho."""
    r = np.asarray(r, float)
    m = float(r.max())
    return m + float(np.log(np.exp(rho * (r - m)).sum())) / rho


@dataclass
class ProgramProblem:
    """Parameters, goals, the forward model and the cost ("peak" or "effort")."""

    parameters: list[Parameter]
    goals: list[Goal]
    forward: Callable[[dict], Outcome]
    joints: tuple[str, ...]  # the cost's terms: joints (torque ratios), or e.g. "power"
    cost: str = "peak"
    penalty: float = 10.0  # constraint violation (relative units) and cost step at failures

    def __post_init__(self):
        if self.cost not in ("peak", "effort"):
            raise ValueError(f"cost must be 'peak' or 'effort', got {self.cost!r}")
        names = [p.name for p in self.parameters]
        if not names or len(set(names)) != len(names):
            raise ValueError(f"give at least one parameter, each once; got {names}")

    @property
    def start(self) -> np.ndarray:
        return np.array([p.start for p in self.parameters])

    @property
    def scale(self) -> np.ndarray:
        return np.array([p.scale for p in self.parameters])

    def bounds_u(self) -> tuple[np.ndarray, np.ndarray]:
        lo = np.array([p.lower for p in self.parameters])
        hi = np.array([p.upper for p in self.parameters])
        return (lo - self.start) / self.scale, (hi - self.start) / self.scale

    def values(self, u) -> dict:
        """Parameter name -> value at the scaled point u."""
        p = self.start + self.scale * np.asarray(u, float)
        return {q.name: float(x) for q, x in zip(self.parameters, p, strict=True)}


class BudgetExhausted(RuntimeError):
    """The evaluator ran its budget of syntheses."""


class Evaluator:
    """Cached forward evaluations at scaled points u, with failure handling and a history.

    ``max_evaluations``: syntheses allowed; the one after raises BudgetExhausted."""

    cost_scale = 1.0  # the solver's multiplier of the objective

    def __init__(self, problem: ProgramProblem, fd_step: float = 0.05, progress=None,
                 max_evaluations: int = 10**9):  # fmt: skip
        self.problem, self.fd_step, self.progress = problem, fd_step, progress
        self.max_evaluations, self.exhausted = max_evaluations, False
        self.cache: dict[tuple, Outcome] = {}
        self.history: list[dict] = []  # one entry per gradient point (the solver's iterates)
        self.evaluations = 0
        self.failures: list[str] = []

    def outcome(self, u) -> Outcome:
        key = tuple(np.round(np.asarray(u, float), 12))
        if key not in self.cache:
            if self.evaluations >= self.max_evaluations:
                self.exhausted = True
                raise BudgetExhausted(f"{self.evaluations} syntheses run, the budget")
            start = time.perf_counter()
            try:
                out = self.problem.forward(self.problem.values(u))
            except (ValueError, RuntimeError, np.linalg.LinAlgError) as exc:
                out = Outcome(ok=False, reason=f"{type(exc).__name__}: {exc}")
            if out.ok and not _finite(out):
                out = Outcome(ok=False, reason="the forward model returned NaN or inf")
            out.wall_time = time.perf_counter() - start
            self.evaluations += 1
            if not out.ok:
                self.failures.append(out.reason)
            self.cache[key] = out
        return self.cache[key]

    def constraints(self, u) -> np.ndarray:
        """Goal rows (two per goal, >= 0 when met), then epigraph rows s - r_j >= 0 (peak cost)
        evaluated with s = 0 (the solver adds s). Failures: -penalty on every goal row."""
        out, pb = self.outcome(u), self.problem
        rows = []
        for g in pb.goals:
            e = g.error(out.goals[g.name]) if out.ok else pb.penalty
            rows += [g.tol - e, g.tol + e] if out.ok else [-e, -e]
        if pb.cost == "peak":
            rows += [-(out.soft_peaks[j] if out.ok else pb.penalty) for j in pb.joints]
        return np.array(rows)

    def objective(self, u) -> float:
        """The effort (effort cost); 0 for the peak cost (its objective is the epigraph s)."""
        out = self.outcome(u)
        if self.problem.cost == "peak":
            return 0.0
        return out.effort if out.ok else self.problem.penalty

    def jacobian(self, fun, u) -> np.ndarray:
        """Forward differences of fun (vector valued) at u; a failed forward point is replaced
        by the backward one, a column with both failed is zero."""
        u = np.asarray(u, float)
        f0 = np.atleast_1d(fun(u))
        lo, hi = self.problem.bounds_u()
        J = np.zeros((f0.size, u.size))
        for k in range(u.size):
            h = self.fd_step if u[k] + self.fd_step <= hi[k] else -self.fd_step
            for step in (h, -h):
                du = np.zeros_like(u)
                du[k] = step
                if self.outcome(u + du).ok:
                    J[:, k] = (np.atleast_1d(fun(u + du)) - f0) / step
                    break
        return J

    def record_iterate(self, u, s=None) -> dict:
        """Appends the solver's current point to the history (and prints a progress line)."""
        out = self.outcome(u)
        worst = max((abs(g.error(out.goals[g.name])) / g.tol for g in self.problem.goals),
                    default=0.0) if out.ok else np.inf  # fmt: skip
        entry = dict(
            iterate=len(self.history), evaluations=self.evaluations, ok=out.ok,
            peak=max(out.peaks.values()) if out.ok else None,
            cost=self.cost_value(out), goal_violation=worst,
            goals=dict(out.goals), values=self.problem.values(u), u=np.array(u, float),
        )  # fmt: skip
        self.history.append(entry)
        if self.progress:
            text = ", ".join(f"{k} {v:.4g}" for k, v in out.goals.items())
            self.progress(
                f"  iterate {entry['iterate']:3d} ({self.evaluations} syntheses): "
                + (f"cost {entry['cost']:.4g}, {text}" if out.ok else f"failed: {out.reason}")
            )
        return entry

    def best_iterate(self) -> dict:
        """The recorded iterate that meets the goals best (within tolerance: lowest cost)."""
        ok = [h for h in self.history if h["ok"]] or self.history
        return min(ok, key=lambda h: (max(h["goal_violation"], 1.0), h["cost"] or np.inf))

    def cost_value(self, out: Outcome) -> float | None:
        if not out.ok:
            return None
        return max(out.peaks.values()) if self.problem.cost == "peak" else out.effort


def _finite(out: Outcome) -> bool:
    numbers = list(out.goals.values()) + list(out.soft_peaks.values()) + list(out.peaks.values())
    return bool(np.all(np.isfinite(numbers + [out.effort])))
