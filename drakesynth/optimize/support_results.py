"""The support optimisation study's folder, written whole or not at all.

support_ocp.json      the goal, every stage of the continuation (status, iterations, wall
                      time, the solution's contact, momentum and torque checks, its
                      synthesis's agreement) and the command that made it
support_ocp.npz       the best stage (support_study.best_stage): t, q, v, a (N x 12, welded
                      plant), u (N x 9), f_contact (N x 2), f_contact_c (N - 1 x 2), names
support_ocp.png/.pdf  its platform force, central momentum and torque ratios, the synthesis
                      of its programs drawn over them
synthesis/            that synthesis in the main job's layout (motion.npz, figures, replay)
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from drakesynth.model.plant import HINGES
from drakesynth.model.torque_limits import torque_bounds
from drakesynth.optimize.program_figures import save
from drakesynth.outputs.results import staged_dir, write_results
from drakesynth.outputs.results_files import summary_json


def fig_support(plants, stage):
    """Force (body weights), H and the torque ratios of a solved stage and its synthesis."""
    sol, run = stage.solution, stage.synthesis
    weight = plants.plant.CalcTotalMass(plants.plant.CreateDefaultContext()) * 9.81
    fig, (ax_f, ax_h, ax_t) = plt.subplots(3, 1, figsize=(7.5, 9), sharex=True)
    t = sol.t - sol.t[0]
    for k, label in ((0, "$f_x$"), (1, "$f_z$")):
        ax_f.plot(t, sol.lam[:, k] / weight, "o-", ms=3, label=f"{label} optimised")
    ax_h.plot(t, stage.checks["H_back"], "o-", ms=3, label="optimised")
    lo, hi = torque_bounds(plants.tau_names)
    ratio = np.abs(sol.u) / np.where(sol.u >= 0.0, hi, -lo)
    for j, name in enumerate(plants.tau_names):
        ax_t.plot(t, ratio[:, j], "o-", ms=2, label=name)
    if run is not None:
        rec = run.record
        f = sum(rec.contact_force.values())
        ax_f.plot(rec.t, f[:, 0] / weight, "k:", lw=1, label="synthesis of its programs")
        ax_f.plot(rec.t, f[:, 2] / weight, "k--", lw=1)
        ax_h.plot(rec.t, rec.H_back, "k--", lw=1, label="synthesis of its programs")
        cols = [HINGES.index(n) for n in plants.tau_names]
        tau = rec.tau[:, cols]
        ax_t.plot(rec.t, np.max(np.abs(tau) / np.where(tau >= 0.0, hi, -lo), axis=1), "k--",
                  lw=1, label="synthesis: largest")  # fmt: skip
    ax_f.set_ylabel("platform force on the foot [BW]")
    ax_h.set_ylabel("central momentum H [kg m$^2$/s]")
    ax_t.set_ylabel("|torque| / published maximum")
    ax_t.axhline(1.0, color="grey", lw=0.8)
    ax_t.set_xlabel("time since touchdown [s]")
    ax_f.set_title(f"optimised push-off at {stage.scale:g} x the torque maxima")
    for ax in (ax_f, ax_h):
        ax.legend(fontsize=7)
    ax_t.legend(fontsize=6, ncol=3)
    return fig


def write_support_study(out_dir, plants, summary: dict, best, progress=print) -> Path:
    """Writes the folder of the module doc (``best``: support_study.best_stage, or None)."""
    out_dir = Path(out_dir).absolute()
    text = summary_json(summary)  # refuses NaN before anything is written
    with staged_dir(out_dir) as tmp:
        (tmp / "support_ocp.json").write_text(text)
        if best is not None:
            sol = best.solution
            np.savez(tmp / "support_ocp.npz", t=sol.t, q=sol.q, v=sol.v, a=sol.a, u=sol.u,
                     f_contact=sol.lam, f_contact_c=sol.lam_c,
                     tau_names=np.array(plants.tau_names))  # fmt: skip
            save(fig_support(plants, best), tmp / "support_ocp")
            if best.synthesis is not None:
                progress("writing the synthesis of the optimised programs (synthesis/) ...")
                write_results(tmp / "synthesis", best.synthesis.record,
                              {"synthesis_of": "support optimisation", **best.agreement},
                              progress=progress)  # fmt: skip
    return out_dir


def read_start(path, plants):
    """(Guess, force samples (N, 2) [N]) from a written support_ocp.npz, to start another study
    from it (``--start``). Raises StudyError naming the file when it is not one."""
    from drakesynth.errors import StudyError
    from drakesynth.optimize.flight_guess import Guess

    names = ("t", "q", "v", "a", "u", "f_contact")
    try:
        with np.load(path) as d:
            t, q, v, a, u, f = (np.asarray(d[k], float) for k in names)
    except Exception as err:  # not an .npz, a corrupt one, or one without these arrays
        raise StudyError(f"{path}: not a support_ocp.npz of optimize_support.py ({err}); give "
                         "the file a support study wrote") from None  # fmt: skip
    nv = plants.plant.num_velocities()
    widths = dict(q=plants.nq, v=nv, a=nv, u=len(plants.tau_names), f_contact=2)
    for name, x in zip(names[1:], (q, v, a, u, f), strict=True):
        if x.ndim != 2 or x.shape != (len(t), widths[name]):
            need = (len(t), widths[name])
            raise StudyError(f"{path}: its {name} is {x.shape}, this model needs {need}; "
                             "give a file this model wrote")  # fmt: skip
    if t.ndim != 1 or len(t) < 3 or not np.all(np.diff(t) > 0) or not np.all(np.isfinite(q)):
        raise StudyError(f"{path}: its times are not increasing over 3 or more knots, or its "
                         "states are not finite; give a file a support study wrote")  # fmt: skip
    return Guess(t - t[0], q, v, a, u), f
