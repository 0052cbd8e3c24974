"""What an identification hands to a person: summary.json and figures (PNG and PDF), written
into a temporary sibling folder and renamed into place (whole or not at all).

Figures: ``markers`` (measured markers vs the IK model's, x and z against time), ``grf``
(measured F_z, the platform law with the identified k, c on the IK deflections, the synthesis
with the measured programs on the identified platform, and the eq. (12) fit), ``parameters``
(identified k and c with one-sigma error bars, with and without force data, against the truth
when it is known).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from drakesynth.identify.markers import MarkerModel  # noqa: E402
from drakesynth.outputs.results import staged_dir, summary_json  # noqa: E402

SHOWN_MARKERS = ("toe", "knee", "hip", "shoulder", "wrist", "head")


def summary(ident, truth=None, timing=None) -> dict:
    """The identification as a JSON-ready dict (truth: the synthesised motion, when known)."""
    to = ident.takeoff
    out = {
        "contact": {"touchdown_s": ident.touchdown_time, "takeoff_s": ident.takeoff_time,
                    "duration_s": ident.takeoff_time - ident.touchdown_time},
        "takeoff": {"v_com_m_s": to.v_com.tolist(), "v_com_sd": to.v_com_sd.tolist(),
                    "H_back_kg_m2_s": to.H, "H_sd": to.H_sd, "flight_frames": to.frames},
        "ik": {"frames": int(ident.ik.t.size), "marker_rms_mm": 1e3 * float(ident.ik.rms.mean())},
        "platform_markers_only": {**ident.platform_markers_only.as_dict(),
                                  "identifiability": ident.platform_markers_only.report},
        "notes": list(ident.notes),
        "arch_eq3": ident.arch,
    }  # fmt: skip
    if ident.inertia is not None:
        out["inertia_scale"] = {**ident.inertia.as_dict(), "identifiability": ident.inertia.report}
    if ident.platform is not None:
        out["platform"] = {**ident.platform.as_dict(), "identifiability": ident.platform.report}
    if ident.reaction_fit is not None:
        fit = ident.reaction_fit
        params = {k: v for k, v in fit.params.items() if v is not None}
        finite = lambda v: float(v) if np.isfinite(v) else None  # noqa: E731 (JSON: no inf)
        stderr = {k: finite(v) for k, v in fit.stderr.items()}
        out["reaction_fit_eq12"] = dict(stance=ident.stance, params=params, stderr=stderr,
                                        r2=fit.r2, condition=finite(fit.condition))  # fmt: skip
    if truth is not None:
        law = truth.law
        out["truth"] = {
            "stiffness": law.stiffness,
            "damping": law.damping,
            "takeoff_v_com": truth.takeoff_v_com.tolist(),
            "takeoff_H": truth.takeoff_H,
        }
        err = {"takeoff_v_com_rel": float(np.max(np.abs(to.v_com - truth.takeoff_v_com))
                                          / np.linalg.norm(truth.takeoff_v_com)),
               "takeoff_H_rel": to.H / truth.takeoff_H - 1.0}  # fmt: skip
        if ident.platform is not None:
            err["stiffness_rel"] = ident.platform.values[0] / law.stiffness - 1.0
            err["damping_rel"] = ident.platform.values[1] / law.damping - 1.0
        out["errors"] = err
    if timing:
        out["wall_time_s"] = timing
    return out


def _save(fig, folder: Path, name: str) -> list[Path]:
    paths = [folder / f"{name}.png", folder / f"{name}.pdf"]
    for p in paths:
        fig.savefig(p, dpi=110)
    plt.close(fig)
    return paths


def figures(folder: Path, ident, markers, force, plant, instance, truth=None, computed=None
            ) -> list[Path]:  # fmt: skip
    folder.mkdir(parents=True, exist_ok=True)
    model = MarkerModel(plant, instance, markers.names)
    p_model = model.trajectory(plant.CreateDefaultContext(), ident.ik.q)
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for name in [n for n in SHOWN_MARKERS if n in markers.names]:
        j = markers.names.index(name)
        for k, ax in enumerate(axes):
            line = ax.plot(markers.t, markers.p[:, j, k], "o", ms=3, label=f"{name} measured")[0]
            ax.plot(ident.ik.t, p_model[:, j, k], "-", color=line.get_color(), lw=1)
    axes[0].set_ylabel("x [m]")
    axes[1].set_ylabel("z [m]")
    axes[1].set_xlabel("t [s]")
    axes[0].legend(fontsize=7, ncol=3)
    axes[0].set_title(f"markers: measured (dots) vs IK model (lines), rms "
                      f"{1e3 * ident.ik.rms.mean():.1f} mm")  # fmt: skip
    out = _save(fig, folder, "markers")
    fig, ax = plt.subplots(figsize=(8, 4))
    if force is not None:
        ax.plot(force.t, force.F[:, 1], lw=0.8, label="measured F_z (plate)")
    if ident.platform is not None:
        k, c = ident.platform.values[:2]
        d = ident.deflection + ident.platform.values[2]
        dd = np.gradient(d, ident.ik.t, axis=0)
        Fm = np.sum(np.where(d > 0, np.maximum(k * d + c * dd, 0.0), 0.0), axis=1)
        ax.plot(ident.ik.t, Fm, "s", ms=4, label="platform law, identified k, c on IK deflections")
    if computed is not None:
        ax.plot(computed.t, computed.plate[:, 1], lw=1.2,
                label="synthesis: measured programs on the identified platform")  # fmt: skip
    if ident.reaction_fit is not None:
        tt = force.t
        ax.plot(tt, ident.reaction_fit.program.evaluate(tt)[0], "--",
                label=f"eq. (12) fit, R^2 = {ident.reaction_fit.r2:.3f}")  # fmt: skip
    ax.set_xlabel("t [s]")
    ax.set_ylabel("vertical reaction [N]")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)
    else:
        ax.set_title("no force data")
    out += _save(fig, folder, "grf")
    fig, axes = plt.subplots(1, 2, figsize=(8, 3.5))
    for ax, i, name, unit in ((axes[0], 0, "stiffness", "N/m"), (axes[1], 1, "damping", "N s/m")):
        rows = [("markers + force", ident.platform), ("markers only", ident.platform_markers_only)]
        for x, (label, est) in enumerate(rows):
            if est is None:
                continue
            sd = est.stderr[i] if est.bootstrap_stderr is None else est.bootstrap_stderr[i]
            ax.errorbar([x], [est.values[i]], yerr=[sd], fmt="o", capsize=4, label=label)
        if truth is not None:
            ax.axhline(getattr(truth.law, name), color="k", lw=0.8, ls=":", label="truth")
        ax.set_xticks([0, 1], ["+ force", "markers only"])
        ax.set_title(f"{name} per contact point [{unit}]")
    axes[1].legend(fontsize=7)
    fig.tight_layout()
    out += _save(fig, folder, "parameters")
    return out


def write_outputs(out_dir, summary_dict: dict, make_figures) -> Path:
    """summary.json and ``make_figures(folder)`` into out_dir, atomically."""
    out_dir = Path(out_dir).absolute()
    text = summary_json(summary_dict)  # raises on NaN/inf before anything is written
    with staged_dir(out_dir) as tmp:
        (tmp / "summary.json").write_text(text)
        make_figures(tmp / "figures")
    return out_dir
