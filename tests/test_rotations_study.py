"""The rotations-limit study's packaged result beside a run
(drakesynth.studies.rotations_study)."""

from __future__ import annotations

import json

import pytest

from drakesynth.studies.push_off_programs import SHOWCASE_PUSH_OFF
from drakesynth.studies.rotations_limit_runs import STUDY, combine_runs
from drakesynth.studies.rotations_study import (
    ROTATIONS_LIMIT,
    least_found,
    rotations_study_entry,
    rotations_study_lines,
)


def study_file(tmp_path, counts):
    """A combined study file as ``rotations_limit.py --combine`` writes it."""
    folders = []
    for n, push, flight in counts:
        folder = tmp_path / f"run{n:g}"
        folder.mkdir()
        row = dict(rotations=n, push_off=dict(peak_ratio=push, target_reached=True),
                   flight=dict(peak_ratio=flight), least_ratio=max(push, flight))  # fmt: skip
        summary = dict(study=STUDY, config={"v_z": 4.4}, rows=[row], wall_time_s=1.0)
        (folder / "summary.json").write_text(json.dumps(summary))
        folders.append(folder)
    path = tmp_path / "rotations_limit.json"
    path.write_text(json.dumps(combine_runs(folders)))
    return path


def test_a_run_is_set_beside_the_least_found_for_its_nearest_count(tmp_path):
    path = study_file(tmp_path, [(2.0, 1.2, 0.8), (4.0, 2.0, 2.5)])
    entry = rotations_study_entry(3.0, 3.965, path)
    assert entry["rotations"] == 4.0 and entry["least_found_ratio"] == 2.5
    assert entry["ratio_to_least_found"] == pytest.approx(1.2)
    assert entry["beyond_allowance"]
    (line,) = rotations_study_lines(entry)
    assert line == ("rotations study: least peak torque ratio found 2: 1.20 x, 4: 2.50 x; "
                    "this run 3.00 x for 4 rotations (1.20 x the least found), EXCEEDS "
                    "the 1.5 x allowance")  # fmt: skip
    within = rotations_study_entry(1.2, 2.02, path)
    assert within["ratio_to_least_found"] == pytest.approx(1.0)
    assert not within["beyond_allowance"] and "EXCEEDS" not in rotations_study_lines(within)[0]


def test_the_nearest_count_is_taken_when_two_lie_within_half_a_rotation(tmp_path):
    path = study_file(tmp_path, [(3.0, 2.0, 1.0), (3.5, 2.4, 1.2)])
    entry = rotations_study_entry(2.4, 3.45, path)
    assert entry["rotations"] == 3.5 and entry["ratio_to_least_found"] == pytest.approx(1.0)


def test_a_count_the_study_did_not_run_has_no_least_found(tmp_path):
    entry = rotations_study_entry(2.0, 3.0, study_file(tmp_path, [(2.0, 1.2, 0.8)]))
    assert entry["least_found_ratio"] is None and entry["ratio_to_least_found"] is None
    assert "no count of the study within 0.5" in rotations_study_lines(entry)[0]


def test_the_packaged_study_holds_2_3_and_4_rotations_from_the_showcase_settings():
    """The runs of the module's docstring, each with the showcase's settings: 2 and 4
    rotations from stage 6 of the packaged push-off chain, 3 from the packaged file."""
    rows = least_found()
    assert [r["rotations"] for r in rows] == [2.0, 3.0, 4.0]
    for r in rows:  # the whole motion's ratio is the larger of its two phases
        assert r["least_ratio"] == max(r["push_off_ratio"], r["flight_ratio"])
        assert r["takeoff_goals_met"]
    runs = json.loads(ROTATIONS_LIMIT.read_text())["runs"]
    for run in runs:  # the command of the module's docstring
        config = run["config"]
        assert config["solver"] == "cobyqa" and config["tuck"] == [10, 32, 2.0, 2.0]
        assert config["max_evaluations"] == 200 and config["takeoff_pitch_deg"] == [5.0, 20.0]
    assert [run["config"]["start"] for run in runs] == [
        "showcase_push_off.json (stage 6)",
        "showcase_push_off.json (stage 7, the packaged file)",
        "showcase_push_off.json (stage 6)",
    ]
    assert [r["v_z"] for r in rows] == [3.2, 4.4, 4.4]
    # three rotations with the flight's iteration limit raised (module doc): the flight went
    # below its push-off, so the push-off's ratio is the whole motion's
    assert runs[1]["config"]["flight_iterations"] == 1500
    assert rows[1]["flight_ratio"] < rows[1]["push_off_ratio"] == rows[1]["least_ratio"]
    # the four-rotation run's push-off is the packaged file
    packaged = json.loads(SHOWCASE_PUSH_OFF.read_text())
    assert rows[2]["push_off_ratio"] == pytest.approx(packaged["cost"], rel=1e-9)
