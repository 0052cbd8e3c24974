"""The rotations-limit study's outputs: its summary, figure and files, and several runs as one.

``study_summary`` turns the rows of :func:`drakesynth.studies.rotations_limit.rotations_limit`
into summary.json's, ``save_lowest_programs`` writes each count's lowest solved flight as a
flight-programs file and ``write_run`` the summary with its figure into a folder.

Each count of the rotations-limit study takes 15-40 min on one core, so the counts are often
run alone (``systems/rotations_limit.py --rotations N --out DIR``), each with its own
take-off goals (``--v-z``). ``combine_runs`` reads their ``summary.json`` files and returns
one summary: the rows sorted by the number of rotations, each with the configuration of the
run it came from (``row["run"]``), so ``fig_rotations_limit`` draws 2, 3 and 4 rotations
together.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np

from drakesynth.optimize.flight_ocp import FlightOcpConfig
from drakesynth.optimize.push_off_problem import takeoff_for_rotations
from drakesynth.outputs.plausibility import ECCENTRIC_ALLOWANCE
from drakesynth.outputs.results_files import summary_json
from drakesynth.studies.flight_programs_check import save_stage_programs

STUDY = "least peak torque ratio against the number of tucked rotations"


def save_lowest_programs(rows, folder, progress=print) -> None:
    """Writes each row's lowest solved flight (even when a later stage failed) as
    ``flight_programs_<N>.json`` in ``folder``; the check's outcome goes into the row
    (``progress`` is told when the check refuses one)."""
    for row in rows:
        lowest = (row["flight"] or {}).get("lowest")
        if not lowest:
            continue
        sol, plants = lowest["solution"], lowest["plants"]
        info = dict(solver=FlightOcpConfig.solver, status=sol.status,
                    torque_scale=lowest["scale"], rotations=row["rotations"])  # fmt: skip
        name = f"flight_programs_{row['rotations']:g}.json"
        row["flight"]["programs_check"] = save_stage_programs(
            Path(folder) / name, plants, sol, row["takeoff_state"], info, progress
        )


def study_summary(config, rows, wall_time_s: float) -> dict:
    """summary.json of one run of the study (``config`` its LimitConfig)."""
    return dict(study=STUDY, config=config_dict(config),
                takeoff_goals=takeoff_targets(config.rotations, config.v_z),
                rows=summary_rows(rows), wall_time_s=wall_time_s)  # fmt: skip


def write_run(summary: dict, folder) -> None:
    """summary.json and rotations_limit.png/.pdf into ``folder``."""
    folder = Path(folder)
    (folder / "summary.json").write_text(summary_json(summary))
    fig = fig_rotations_limit(summary["rows"])
    for ext in ("png", "pdf"):
        fig.savefig(folder / f"rotations_limit.{ext}", dpi=150)


def read_run(folder) -> dict:
    """A rotations-limit run's summary.json (ValueError naming the folder otherwise)."""
    path = Path(folder) / "summary.json"
    if not path.is_file():
        raise ValueError(f"{folder}: no summary.json; give a folder rotations_limit.py wrote")
    try:
        summary = json.loads(path.read_text())
    except json.JSONDecodeError as err:
        note = f"{path}: not JSON ({err.msg}); give a rotations_limit.py summary"
        raise ValueError(note) from None
    if not isinstance(summary, dict) or summary.get("study") != STUDY or not summary.get("rows"):
        raise ValueError(f"{path}: not a rotations_limit.py summary with rows")
    return summary


def combine_runs(folders) -> dict:
    """The summaries of ``folders`` as one: rows sorted by rotations, each tagged with its
    run's folder, configuration and take-off goals; one row per number of rotations."""
    rows, runs = [], []
    for folder in folders:
        summary = read_run(folder)
        config = summary.get("config", {})
        runs.append(dict(folder=str(folder), config=config,
                         wall_time_s=summary.get("wall_time_s")))  # fmt: skip
        goals = summary.get("takeoff_goals", {})
        for row in summary["rows"]:
            n = row["rotations"]
            if any(r["rotations"] == n for r in rows):
                raise ValueError(f"{folder}: {n:g} rotations again (one run per count)")
            run = dict(folder=str(folder), v_z=config.get("v_z"),
                       takeoff_goals=goals.get(f"{n:g}"))  # fmt: skip
            rows.append({**row, "run": run})
    rows.sort(key=lambda r: r["rotations"])
    total = sum(r["wall_time_s"] or 0.0 for r in runs)
    return dict(study=STUDY + " (runs combined)", runs=runs, rows=rows, wall_time_s=total)


def takeoff_targets(rotations, v_z=None) -> dict:
    """N -> the take-off goals (H_back, v_z_ref) of its push-off problem (for the summary)."""
    return {f"{n:g}": takeoff_for_rotations(n, v_z) for n in rotations}


def summary_rows(rows) -> list:
    """The rows without the study objects and arrays, for summary.json."""
    out = []
    for row in rows:
        row = dict(row)
        if row.get("flight"):
            row["flight"] = {k: v for k, v in row["flight"].items() if k != "lowest"}
        if "takeoff_state" in row:
            row["takeoff_state"] = np.asarray(row["takeoff_state"]).tolist()
        out.append(row)
    return out


def config_dict(config) -> dict:
    """A LimitConfig as JSON (its start file by name)."""
    d = dataclasses.asdict(config)
    d["start"] = None if config.start is None else Path(config.start).name
    return d


def fig_rotations_limit(rows):
    """Least peak torque ratio reached against the number of rotations: push-off, flight and
    the whole motion, with the published maxima (1 x) and the eccentric allowance (1.5 x)."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    n = [r["rotations"] for r in rows]
    push = [r["push_off"]["peak_ratio"] for r in rows]
    flight = [(r["flight"] or {}).get("peak_ratio") for r in rows]
    least = [r["least_ratio"] for r in rows]
    for values, style, label in ((push, "s--", "push-off (program optimisation)"),
                                 (flight, "o--", "flight (OCP, lowest torque scale solved)"),
                                 (least, "k^-", "whole motion (larger of the two)")):  # fmt: skip
        ax.plot(n, [np.nan if v is None else v for v in values], style, label=label)
    for r in rows:
        if not r["push_off"]["target_reached"]:
            ax.annotate("take-off goal missed", (r["rotations"], r["push_off"]["peak_ratio"]),
                        textcoords="offset points", xytext=(4, 6), fontsize=7)  # fmt: skip
        takeoff = r["push_off"].get("takeoff")
        if takeoff:  # the counts may come from runs with other take-off goals (--v-z)
            ax.annotate(f"take-off v_z {takeoff['com_velocity_m_s'][1]:.2f} m/s",
                        (r["rotations"], r["push_off"]["peak_ratio"]),
                        textcoords="offset points", xytext=(4, -12), fontsize=7)  # fmt: skip
    ax.axhspan(0.0, 1.0, color="tab:green", alpha=0.12, label="within published maxima")
    ax.axhline(
        ECCENTRIC_ALLOWANCE,
        color="tab:red",
        ls=":",
        label=f"{ECCENTRIC_ALLOWANCE:g} x (eccentric allowance)",
    )
    ax.set_xlabel("backward tucked rotations")
    ax.set_ylabel("least peak |tau| / published maximum")
    ax.set_xticks(n)
    ax.set_ylim(bottom=0.0)
    ax.legend(fontsize=7)
    ax.set_title("Rotations against the human torque bounds", fontsize=9)
    fig.tight_layout()
    return fig
