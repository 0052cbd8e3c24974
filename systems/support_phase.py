"""The support phase of the backward somersault: touchdown on the compliant platform, push-off,
take-off (METHOD.md section 5; the paper's Figs. 3, 4, 5, 7 and 8).

    python systems/support_phase.py --out results/support
runs the default push-off (drakesynth.support.PushOffConfig), prints the summary and writes
support_foot_points, support_forces, support_displacements, support_momentum and
support_com_velocity (.png and .pdf). ``--continuous`` uses the continuous plant (slow),
``--reaction`` runs the prescribed-reaction rebound jump (eq. 12) instead.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from drakesynth.plant import CONTACT_POINTS  # noqa: E402
from drakesynth.support import (  # noqa: E402
    PlantMode,
    PushOffConfig,
    ReactionConfig,
    build_support,
    push_off_programs,
    run_prescribed_reaction,
    run_push_off,
)

LABELS = {"heel": "1 heel", "metatarsal_medial": "2 metatarsus (medial)",
          "metatarsal_lateral": "2 metatarsus (lateral)", "toe": "3 toe"}  # fmt: skip


def build_diagram(config: PushOffConfig | None = None, meshcat=None):
    """The push-off diagram (SupportSystems: diagram, plant, synthesizer, recorder)."""
    from drakesynth.constraints import CoordinateProgram

    config = config or PushOffConfig()
    programs = [CoordinateProgram(j, p) for j, p in push_off_programs(config).items()]
    return build_support(programs, config.mode, meshcat=meshcat)


def run(config: PushOffConfig | None = None, out: Path | None = None, meshcat=None):
    """Runs the push-off; writes the figures into ``out`` (if given); returns SupportResult."""
    result = run_push_off(config, meshcat=meshcat)
    if out is not None:
        write_figures(result, out)
    return result


def _save(fig, out: Path, name: str) -> None:
    fig.tight_layout()
    for ext in ("png", "pdf"):
        fig.savefig(out / f"{name}.{ext}", dpi=150)
    plt.close(fig)


def write_figures(result, out: Path) -> None:
    """Figs. 3, 4, 5, 7, 8 of the paper for a SupportResult (support samples only)."""
    out.mkdir(parents=True, exist_ok=True)
    rec, t_off = result.record, result.takeoff_time
    keep = rec.t <= t_off + 1e-12
    t = rec.t[keep] * 1e3
    fig, ax = plt.subplots(figsize=(6, 4))
    for n in CONTACT_POINTS:
        p = rec.p_WContact[n][keep]
        ax.plot(p[:, 0] * 100, p[:, 2] * 100, label=LABELS[n])
        ax.plot(p[0, 0] * 100, p[0, 2] * 100, "k.")
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set(xlabel="x [cm]", ylabel="z [cm]", title="Foot points during support (Fig. 3)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(fontsize=8)
    _save(fig, out, "support_foot_points")
    fig, ax = plt.subplots(figsize=(6, 4))
    for n in CONTACT_POINTS:
        (line,) = ax.plot(t, rec.contact_force[n][keep, 2], label=f"{LABELS[n]}, vertical")
        ax.plot(t, rec.contact_force[n][keep, 0], "--", color=line.get_color(), lw=0.8)
    ax.set(xlabel="t [ms]", ylabel="force [N]", title="Contact forces (Fig. 4; dashed: horizontal)")
    ax.legend(fontsize=8)
    _save(fig, out, "support_forces")
    fig, ax = plt.subplots(figsize=(6, 4))
    for n in CONTACT_POINTS:
        ax.plot(t, rec.p_WContact[n][keep, 2] * 100, label=LABELS[n])
    ax.set(xlabel="t [ms]", ylabel="z [cm]", title="Vertical displacement of the points (Fig. 5)")
    ax.legend(fontsize=8)
    _save(fig, out, "support_displacements")
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(t, rec.H_back[keep])
    ax.set(
        xlabel="t [ms]", ylabel="H [kg m²/s]", title="Central angular momentum, backward + (Fig. 7)"
    )  # noqa: E501
    _save(fig, out, "support_momentum")
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(t, rec.v_WCcm[keep, 0], label="1 horizontal")
    ax.plot(t, rec.v_WCcm[keep, 2], label="2 vertical")
    ax.set(xlabel="t [ms]", ylabel="v [m/s]", title="Centre-of-mass velocity (Fig. 8)")
    ax.legend()
    _save(fig, out, "support_com_velocity")


def _printable(value):
    if isinstance(value, dict):
        return {k: _printable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_printable(v) for v in value]
    return round(float(value), 4) if isinstance(value, (float, np.floating)) else value


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("results/support"), help="output folder")
    parser.add_argument("--continuous", action="store_true", help="continuous plant (radau3)")
    parser.add_argument("--reaction", action="store_true", help="prescribed-reaction jump")
    parser.add_argument("--meshcat", action="store_true", help="show the push-off in Meshcat")
    args = parser.parse_args(argv)
    if args.reaction:
        result = run_prescribed_reaction(ReactionConfig())
        write_figures(result, args.out)
    else:
        config = PushOffConfig()
        if args.continuous:
            config.mode = PlantMode(time_step=0.0)
        meshcat = None
        if args.meshcat:
            from pydrake.geometry import StartMeshcat

            meshcat = StartMeshcat()
        result = run(config, args.out, meshcat)
    print(json.dumps(_printable(result.summary), indent=1))
    print(f"plant: {result.plant_mode}; wrote figures into {args.out}")


if __name__ == "__main__":
    main()
