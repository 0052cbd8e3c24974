"""Several rotations-limit runs as one study: their rows on one figure.

Each count of the rotations-limit study takes 15-40 min on one core, so the counts are often
run alone (``systems/rotations_limit.py --rotations N --out DIR``), each with its own
take-off goals (``--v-z``). ``combine_runs`` reads their ``summary.json`` files and returns
one summary: the rows sorted by the number of rotations, each with the configuration of the
run it came from (``row["run"]``), so ``fig_rotations_limit`` draws 2, 3 and 4 rotations
together.
"""

from __future__ import annotations

import json
from pathlib import Path

STUDY = "least peak torque ratio against the number of tucked rotations"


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
