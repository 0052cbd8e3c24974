"""Results of a flight optimisation in the main job's layout: record, summary, extra figures.

The record holds the solution's cubic Hermite samples at the knots and collocation midpoints on
the 16-DoF model (arch at rest, its torques the weld's reaction; drakesynth.optimize.flight_check),
phase "flight", so drakesynth.outputs.results writes it as it writes the synthesis.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from drakesynth.model.plant import HINGES
from drakesynth.model.torque_limits import peak_torque_ratio, torque_bounds
from drakesynth.optimize.flight_check import hermite_samples
from drakesynth.optimize.flight_guess import pelvis_coeffs
from drakesynth.outputs.record import MotionRecord, record_from_states


def solution_record(plants, sol, arch_torques) -> MotionRecord:
    """The optimised flight as a MotionRecord (2N - 1 samples); arch_torques (2N - 1, 4)."""
    t, q, _, v, a, u, _ = hermite_samples(sol)
    fq, fv = plants.to_full(q, v)
    _, fa = plants.to_full(q, a)
    tau = plants.hinge_torques_full(u, arch_torques)
    full = plants.full
    rates = fv[:, [full.GetJointByName(n).velocity_start() for n in HINGES]]
    return record_from_states(full, t, np.hstack([fq, fv]), fa, tau, tau * rates, "flight")


def flight_summary(plants, ocp, sol, check, costs, guess_costs, guess_tau, extra=None) -> dict:
    """The numbers of summary.json (see systems/optimize_flight.py)."""
    names = list(plants.tau_names)
    c = pelvis_coeffs(plants.plant)
    phi = sol.q @ c
    out = {
        "solver": ocp.config.solver,
        "status": sol.status,
        "iterations": sol.iterations,
        "wall_time_s": sol.wall_time,
        "knots": ocp.config.knots,
        "cost_name": ocp.config.cost,
        "cost": sol.cost,
        "costs_optimised": costs,
        "costs_warm_start": guess_costs,
        "constraint_violation_max_scaled": sol.violation,
        "torque_scale": ocp.config.torque_scale,
        "peak_torque_ratio_optimised": peak_torque_ratio(sol.u, names),
        "peak_torque_ratio_warm_start": peak_torque_ratio(guess_tau, names),
        "flight_time_s": float(sol.t[-1] - sol.t[0]),
        "rotations": float((phi[-1] - phi[0]) / (2 * math.pi)),
        "pelvis_pitch_landing_deg": float(math.degrees(math.remainder(phi[-1], 2 * math.pi))),
        "plant_check": {k: v for k, v in check.items() if not isinstance(v, np.ndarray)},
        "grip_knots": list(ocp.config.grip) if ocp.config.grip else None,
        "grip_force_max_N": float(np.abs(sol.lam).max()),
        "cost_history": sol.history,
    }
    out.update(extra or {})
    return out


def study_outputs(study, takeoff_time: float) -> tuple[MotionRecord, dict]:
    """A FlightStudy's record (the OCP's knots) and its summary.json, with the solves of its
    continuation stages and the take-off's time."""
    sol, plants = study.solution, study.plants
    record = solution_record(plants, sol, study.check["arch_weld_torque_samples"])
    columns = ("torque_scale", "status", "iterations", "wall_time_s", "power_limit_w")
    extra = {"synthesis_time_s": study.synthesis_time, "takeoff_time_s": takeoff_time,
             "solve_time_total_s": sum(s[3] for s in study.stages),
             "solves": [dict(zip(columns, s, strict=True)) for s in study.stages]}  # fmt: skip
    summary = flight_summary(plants, study.ocp, sol, study.check, study.costs,
                             study.guess_costs, study.guess_tau, extra)  # fmt: skip
    return record, summary


def fig_torque_comparison(names, t_syn, tau_syn, t_opt, tau_opt, scale=1.0):
    """Synthesised vs optimised torque per muscular hinge, the published maxima drawn."""
    import matplotlib.pyplot as plt

    lower, upper = torque_bounds(names)
    n = len(names)
    cols = 3
    fig, axes = plt.subplots(math.ceil(n / cols), cols, figsize=(11, 2.3 * math.ceil(n / cols)))
    for k, (ax, name) in enumerate(zip(axes.flat, names, strict=False)):
        ax.plot(t_syn, tau_syn[:, k], color="0.5", label="synthesised (eq. 8)")
        ax.plot(t_opt, tau_opt[:, k], color="C0", label="optimised")
        for bound in (lower[k], upper[k]):
            ax.axhline(bound, color="C3", lw=0.8, ls="--")
            if scale != 1.0:
                ax.axhline(scale * bound, color="C3", lw=0.6, ls=":")
        ax.set_title(name, fontsize=9)
        ax.set_ylabel("N m", fontsize=8)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=7)
    fig.supxlabel("t [s]")
    fig.suptitle("joint torques; red dashed: published maxima (dotted: bound used)")
    fig.tight_layout()
    return fig


def fig_cost_history(history, label):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.2))
    ax.semilogy(np.arange(len(history)), np.maximum(np.abs(history), 1e-300), marker=".")
    ax.set_xlabel("iteration")
    ax.set_ylabel(label)
    ax.set_title("objective over the solver's iterations")
    fig.tight_layout()
    return fig


def save_figure(fig, folder, stem) -> list:
    import matplotlib.pyplot as plt

    folder.mkdir(parents=True, exist_ok=True)
    paths = [folder / f"{stem}.{ext}" for ext in ("png", "pdf")]
    for p in paths:
        fig.savefig(p, dpi=120)
    plt.close(fig)
    return paths


def write_flight_study(out, study, record, summary, replay=True) -> Path:
    """Writes a FlightStudy into the folder ``out`` whole or not at all: the main job's files
    and figures (drakesynth.outputs.results.write_results) of ``record`` and ``summary``, the
    synthesised against the optimised torques and the objective over the iterations; an
    existing ``out`` is replaced only once everything is written."""
    from drakesynth.optimize.flight_study import synthesised_muscle_torques
    from drakesynth.outputs.results import staged_dir, write_results

    sol, config = study.solution, study.ocp.config
    out = Path(out).absolute()
    with staged_dir(out) as stage:
        write_results(stage, record, summary, replay=replay)
        names = list(study.plants.tau_names)
        syn = synthesised_muscle_torques(study.run, names)
        fig = fig_torque_comparison(
            names, study.run.samples_t, syn, sol.t, sol.u, config.torque_scale
        )
        save_figure(fig, stage / "figures", "torques_synthesised_vs_optimised")
        label = f"{config.solver} objective ({config.cost}, x {config.cost_weight:g})"
        save_figure(fig_cost_history(sol.history, label), stage / "figures", "cost")
    return out
