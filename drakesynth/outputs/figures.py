"""Figures of a synthesised motion, after the paper's Figs. 3-9 (METHOD.md, "Outputs"), plus
joint power. Each figure is saved as PNG and PDF; phase boundaries are dashed lines.
"""

from __future__ import annotations

import multiprocessing as mp
import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import matplotlib

if not os.environ.get("MPLBACKEND"):
    matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from drakesynth.model.plant import CONTACT_POINTS  # noqa: E402
from drakesynth.model.torque_limits import JOINT_MAXIMA  # noqa: E402
from drakesynth.outputs.figures_grip import fig_grip_force  # noqa: E402
from drakesynth.outputs.record import PHASES, MotionRecord  # noqa: E402

#: The joints of the paper's Fig. 9.
TORQUE_JOINTS = ("ankle", "knee", "hip", "shoulder")
_COLOURS = dict(
    zip(CONTACT_POINTS, ("tab:red", "tab:orange", "tab:olive", "tab:green"), strict=True)
)
_LABELS = {p: p.replace("_", " ") for p in CONTACT_POINTS}


def phase_boundaries(record: MotionRecord) -> list[tuple[float, str]]:
    """(time of the first sample of a phase, phase name) at every change of phase."""
    change = np.flatnonzero(np.diff(record.phase) != 0) + 1
    return [(float(record.t[i]), PHASES[int(record.phase[i])]) for i in change]


def _mark_phases(ax, record):
    for t, name in phase_boundaries(record):
        ax.axvline(t, color="0.4", ls="--", lw=0.8)
        ax.annotate(name, (t, 1.0), xycoords=("data", "axes fraction"), xytext=(3, -10),
                    textcoords="offset points", fontsize=8, color="0.3")  # fmt: skip


def _time_axes(n, title, record, height=2.2):
    fig, axes = plt.subplots(n, 1, sharex=True, figsize=(7.0, 0.8 + height * n), squeeze=False)
    axes = axes[:, 0]
    for ax in axes:
        _mark_phases(ax, record)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    axes[0].set_title(title)
    return fig, axes


def _support(record):
    mask = record.phase_mask("support")
    return mask if mask.any() else np.ones(len(record), bool)


def fig_contact_paths(record):
    mask = _support(record)
    fig, ax = plt.subplots(figsize=(7.0, 4.0))
    for p in CONTACT_POINTS:
        xz = record.p_WContact[p][mask][:, [0, 2]] * 1e3
        ax.plot(xz[:, 0], xz[:, 1], color=_COLOURS[p], label=_LABELS[p])
        ax.plot(xz[:1, 0], xz[:1, 1], "o", color=_COLOURS[p], ms=4)
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("z [mm] (platform top at 0)")
    ax.set_title("Foot contact points during support (dot = start)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return fig


def fig_contact_forces(record):
    fig, axes = _time_axes(2, "Contact forces at the foot points", record)
    for ax, axis, label in zip(
        axes, (2, 0), ("vertical F_z [N]", "horizontal F_x [N]"), strict=True
    ):
        mask = _support(record)
        for p in CONTACT_POINTS:
            ax.plot(record.t[mask], record.contact_force[p][mask, axis], color=_COLOURS[p],
                    label=_LABELS[p])  # fmt: skip
        ax.set_ylabel(label)
        ax.set_xlim(record.t[mask][0], record.t[mask][-1])
    axes[0].legend(fontsize=8)
    return fig


def fig_contact_displacement(record):
    mask = _support(record)
    fig, (ax,) = _time_axes(1, "Vertical displacement of the contact points (support)", record, 3.2)
    for p in CONTACT_POINTS:
        ax.plot(
            record.t[mask], record.p_WContact[p][mask, 2] * 1e3, color=_COLOURS[p], label=_LABELS[p]
        )
    ax.set_ylabel("z [mm] (platform top at 0)")
    ax.set_xlim(record.t[mask][0], record.t[mask][-1])
    ax.legend(fontsize=8)
    return fig


def stick_frames(
    record: MotionRecord, per_rotation: int = 8, support_frames: int = 6, max_frames: int = 48
) -> np.ndarray:
    """Sample indices for the stick sequence: evenly in time during support, one every
    1/``per_rotation`` turn of the base pitch in flight, always the first and last sample."""
    i_pitch = next((i for i, n in enumerate(record.q_names) if n in ("base_qz", "theta")), 2)
    idx = [0, len(record) - 1]
    sup = np.flatnonzero(record.phase_mask("support"))
    if sup.size:
        idx += list(sup[np.linspace(0, sup.size - 1, support_frames).round().astype(int)])
    fl = np.flatnonzero(~record.phase_mask("support"))
    if fl.size:
        turn = np.abs(record.q[fl, i_pitch] - record.q[fl[0], i_pitch]) * per_rotation / (2 * np.pi)
        steps = np.floor(turn)
        idx += list(fl[np.flatnonzero(np.diff(steps, prepend=-1.0) != 0)])
        if len(fl) > 1 and steps[-1] < 2:  # hardly any rotation: spread in time instead
            idx += list(fl[np.linspace(0, fl.size - 1, support_frames).round().astype(int)])
    idx = np.unique(idx)
    if idx.size > max_frames:
        idx = idx[np.linspace(0, idx.size - 1, max_frames).round().astype(int)]
    return idx


def fig_stick_sequence(record, plant=None, context=None, per_row: int = 12, spacing: float = 1.0):
    """Stick figures at :func:`stick_frames`, each shifted so its CoM is at ``k * spacing``
    along x (heights are true); rows of ``per_row`` frames."""
    from drakesynth.model.scheme import draw_stick

    if plant is None:
        from drakesynth.model.plant import make_plant

        plant = make_plant(platform=False).plant
    context = context if context is not None else plant.CreateDefaultContext()
    i_x = next((i for i, n in enumerate(record.q_names) if n in ("base_x", "x")), 0)
    frames = stick_frames(record)
    rows = int(np.ceil(len(frames) / per_row))
    per_row = int(np.ceil(len(frames) / rows))  # balanced rows
    z_lo = min(-0.1, float(record.p_WCcm[:, 2].min()) - 1.0)
    z_hi = float(record.p_WCcm[:, 2].max()) + 1.0
    width, height = per_row * spacing, z_hi - z_lo  # metres drawn per row
    fig, axes = plt.subplots(
        rows, 1, figsize=(1.2 + 0.7 * width, 0.9 + rows * (0.3 + 0.7 * height)), squeeze=False
    )
    for r, ax in enumerate(axes[:, 0]):
        for k, i in enumerate(frames[r * per_row : (r + 1) * per_row]):
            q = record.q[i].copy()
            q[i_x] += k * spacing - record.p_WCcm[i, 0]
            plant.SetPositions(context, q)
            colour = "tab:blue" if PHASES[int(record.phase[i])] == "support" else "k"
            draw_stick(ax, plant, context, colour=colour, lw=1.2)
            ax.annotate(
                f"{record.t[i]:.2f}",
                (k * spacing, z_lo),
                fontsize=7,
                ha="center",
                xytext=(0, 2),
                textcoords="offset points",
            )
        ax.axhline(0.0, color="0.6", lw=0.8)
        ax.set_xlim(-0.6 * spacing, (per_row - 0.4) * spacing)
        ax.set_ylim(z_lo, z_hi)
        ax.set_aspect("equal")
        ax.set_ylabel("z [m]")
    axes[-1, 0].set_xlabel(
        "x [m]: frame k with its CoM at x = k m; t [s] below (blue support, black flight)"
    )
    axes[0, 0].set_title("Stick-figure sequence of the motion")
    return fig


def fig_angular_momentum(record):
    fig, (ax,) = _time_axes(1, "Central angular momentum (backward positive)", record, 3.2)
    ax.plot(record.t, record.H_back, "k")
    ax.set_ylabel("H_back [kg m^2/s]")
    return fig


def fig_com_velocity(record):
    fig, (ax,) = _time_axes(1, "Centre-of-mass velocity", record, 3.2)
    ax.plot(record.t, record.v_WCcm[:, 0], label="v_x (forward)")
    ax.plot(record.t, record.v_WCcm[:, 2], label="v_z (up)")
    ax.set_ylabel("v_WCcm [m/s]")
    ax.legend(fontsize=8)
    return fig


def _joint_series(record, data, names, unit, title):
    missing = [n for n in names if n not in record.tau_names]
    if missing:
        raise ValueError(f"joints {missing} not in record.tau_names {record.tau_names}")
    fig, axes = _time_axes(len(names), title, record, 1.6)
    for ax, name in zip(axes, names, strict=True):
        ax.plot(record.t, data[:, record.tau_names.index(name)], "k")
        ax.set_ylabel(f"{name} [{unit}]")
    return fig


def fig_joint_torques(record):
    """Fig. 9: every muscular hinge's torque, its published two-sided range (torque_limits) as
    a green band and 1.5x that range (the eccentric allowance) dotted."""
    names = [n for n in record.tau_names if n in JOINT_MAXIMA]
    fig = _joint_series(record, record.tau, names, "N m", "Joint torques and published maxima")
    for ax, name in zip(fig.axes, names, strict=True):
        lo, hi = JOINT_MAXIMA[name].bounds
        ax.axhspan(lo, hi, color="tab:green", alpha=0.2, lw=0, label="published range")
        ax.hlines([1.5 * lo, 1.5 * hi], record.t[0], record.t[-1], "tab:green", ":", lw=1.0)
    fig.axes[0].legend(loc="upper right", fontsize="small")
    return fig


def fig_joint_power(record):
    return _joint_series(record, record.power, TORQUE_JOINTS, "W", "Joint power (tau * rate)")


#: The figures of a motion, in the paper's order, and the functions that draw them.
FIGURES = {
    "fig3_contact_paths": fig_contact_paths,
    "fig4_contact_forces": fig_contact_forces,
    "fig5_contact_displacement": fig_contact_displacement,
    "fig6_stick_sequence": fig_stick_sequence,
    "fig7_angular_momentum": fig_angular_momentum,
    "fig8_com_velocity": fig_com_velocity,
    "fig9_joint_torques": fig_joint_torques,
    "fig10_joint_power": fig_joint_power,
    "fig11_grip_force": fig_grip_force,
}
#: zlib's fastest level for the PNGs: a third less time to save them than the default level 6,
#: files 13 % larger (measured on the showcase's fig4, fig6, fig9)
PNG_OPTIONS = {"compress_level": 1}
#: Margins of every figure [inches]: fixed, so that no layout pass redraws the figure before
#: it is saved (tight_layout cost about a fifth of the writing).
MARGINS_IN = dict(left=0.95, right=0.2, top=0.4, bottom=0.55, between=0.25)


def _fix_margins(fig) -> None:
    w, h = fig.get_size_inches()
    m = MARGINS_IN
    rows = max(len(fig.axes), 1)
    inner = max(h - m["top"] - m["bottom"], 0.5)
    fig.subplots_adjust(left=m["left"] / w, right=1 - m["right"] / w, top=1 - m["top"] / h,
                        bottom=m["bottom"] / h, hspace=m["between"] * rows / inner)  # fmt: skip


def save_figure(name: str, record: MotionRecord, out_dir, plant=None, context=None) -> list[Path]:
    """Draws figure ``name`` of FIGURES and saves it as PNG and PDF in ``out_dir``."""
    out_dir = Path(out_dir)
    if name == "fig6_stick_sequence":
        fig = fig_stick_sequence(record, plant, context)
    else:
        fig = FIGURES[name](record)
    paths = [out_dir / f"{name}.png", out_dir / f"{name}.pdf"]
    try:
        _fix_margins(fig)
        fig.savefig(paths[0], dpi=150, pil_kwargs=PNG_OPTIONS)
        fig.savefig(paths[1])
    finally:
        plt.close(fig)
    return paths


def make_figures(
    out_dir, record: MotionRecord, plant=None, context=None, names=None, workers: int = 1
) -> list[Path]:
    """Saves fig3..fig10 (or the ``names`` among them) as PNG and PDF in ``out_dir`` (created);
    returns the paths. ``workers`` > 1 draws them in that many forked processes."""
    return render_figures(out_dir, record, plant, context, names, workers)()


def render_figures(out_dir, record, plant=None, context=None, names=None, workers: int = 1):
    """Starts drawing the figures (in ``workers`` forked processes when > 1 and the platform
    can fork; in this process otherwise) and returns a function that waits for them and
    returns their paths, so the caller can write other files meanwhile."""
    unknown = set(names or ()) - set(FIGURES)
    if unknown:
        raise ValueError(f"unknown figures {sorted(unknown)}; choose from {sorted(FIGURES)}")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    chosen = [n for n in FIGURES if names is None or n in names]
    # The stick sequence first: it is the longest to draw.
    chosen.sort(key=lambda n: n != "fig6_stick_sequence")
    if workers <= 1 or plant is not None or "fork" not in mp.get_all_start_methods():
        paths = [p for n in chosen for p in save_figure(n, record, out_dir, plant, context)]
        return lambda: paths
    pool = ProcessPoolExecutor(min(workers, len(chosen)), mp_context=mp.get_context("fork"))
    futures = [pool.submit(save_figure, n, record, out_dir) for n in chosen]

    def wait() -> list[Path]:
        try:
            done = {n: f.result() for n, f in zip(chosen, futures, strict=True)}
        finally:
            pool.shutdown(cancel_futures=True)
        return [p for n in FIGURES if n in done for p in done[n]]

    return wait
