"""The rotations-limit study's packaged result, set against a run (METHOD.md section 6).

``data/rotations_limit.json`` is what ``systems/rotations_limit.py --combine`` wrote of the
runs, one count each, from the default touchdown (113 kg m^2/s) with the showcase's
push-off settings (the script's defaults)::

    python systems/rotations_limit.py --rotations N --v-z V --start S --out <N>
    python systems/rotations_limit.py --combine <2> <3> <4> --out <all>

(N = 2 at V = 3.2, 3 and 4 at 4.4 m/s; S is stage 6 of the packaged push-off chain,
drakesynth.studies.push_off_programs, ``<G>/push_off_parameters.json``, for 2 and 4, and
the packaged file, stage 7, for 3, a run made after that file with ``--flight-iterations
1500``, where the default 500 per torque scale had stopped its flight at 2.5 x; each row
keeps its run's configuration, and the four-rotation run's push-off is the packaged file). For
each count it holds the least peak torque ratio the study reached, an upper bound on the
least reachable (local searches from one start). ``rotations_study_entry`` puts a run's own
peak ratio beside the least found for its number of rotations, so the report says whether
the main job runs the least found, and flags a ratio past the 1.5 x eccentric allowance
that even the study could not bring under it.
"""

from __future__ import annotations

import json
from pathlib import Path

from drakesynth.outputs.plausibility import ECCENTRIC_ALLOWANCE

ROTATIONS_LIMIT = Path(__file__).parent / "data" / "rotations_limit.json"


def least_found(path=ROTATIONS_LIMIT) -> list[dict]:
    """Per number of rotations: the least whole-motion ratio found, with its parts."""
    summary = json.loads(Path(path).read_text())
    out = []
    for row in summary["rows"]:
        push, flight = row["push_off"], row.get("flight") or {}
        out.append(dict(rotations=row["rotations"], least_ratio=row["least_ratio"],
                        push_off_ratio=push["peak_ratio"],
                        flight_ratio=flight.get("peak_ratio"),
                        takeoff_goals_met=bool(push["target_reached"]),
                        v_z=(row.get("run") or {}).get("v_z")))  # fmt: skip
    return out


def rotations_study_entry(peak_ratio: float, rotations: float, path=ROTATIONS_LIMIT) -> dict:
    """A run's peak torque ratio beside the study's least for the nearest count (within 0.5
    rotations; none otherwise)."""
    rows = least_found(path)
    nearest = min(rows, key=lambda r: abs(r["rotations"] - rotations))
    near = abs(nearest["rotations"] - rotations) < 0.5
    least = nearest["least_ratio"] if near else None
    return dict(
        source=f"drakesynth/studies/data/{Path(path).name} (systems/rotations_limit.py)",
        least_found=rows,
        rotations=nearest["rotations"] if near else None,
        this_run_peak_ratio=float(peak_ratio),
        least_found_ratio=least,
        ratio_to_least_found=None if least is None else float(peak_ratio) / least,
        beyond_allowance=float(peak_ratio) > ECCENTRIC_ALLOWANCE,
    )


def rotations_study_lines(entry: dict) -> list[str]:
    """The entry as the report prints it."""
    found = ", ".join(f"{r['rotations']:g}: {r['least_ratio']:.2f} x" for r in entry["least_found"])
    line = f"rotations study: least peak torque ratio found {found}; this run"
    ratio = entry["this_run_peak_ratio"]
    if entry["least_found_ratio"] is None:
        line += f" {ratio:.2f} x (no count of the study within 0.5 of its rotations)"
    else:
        line += (f" {ratio:.2f} x for {entry['rotations']:g} rotations "
                 f"({entry['ratio_to_least_found']:.2f} x the least found)")  # fmt: skip
    if entry["beyond_allowance"]:
        line += f", EXCEEDS the {ECCENTRIC_ALLOWANCE:g} x allowance"
    return [line]
