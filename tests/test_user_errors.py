"""A user's input that a study cannot serve: one line naming the cause and the fix, exit code 2,
and the previous results left as they were. Each script in systems/ and each installed command."""

import pytest

from drakesynth.model.model_sdf import main as model_main
from systems import flight, incompatibility, model_figure, somersault


def run_main(main, argv, capsys):
    """(exit code, the one stderr line) of main(argv)."""
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert err, "no message on stderr"
    assert "Traceback" not in "\n".join(err)
    return exit_info.value.code, err[-1]


@pytest.fixture
def previous_results(tmp_path):
    """An output folder holding an earlier run's file."""
    out = tmp_path / "results"
    out.mkdir()
    (out / "summary.json").write_text('{"earlier": true}')
    return out


def assert_untouched(out):
    assert sorted(p.name for p in out.iterdir()) == ["summary.json"]
    assert (out / "summary.json").read_text() == '{"earlier": true}'


def test_somersault_with_too_little_momentum_for_the_rotations(previous_results, capsys):
    # A tumbling touchdown inside the published range whose push-off (the showcase's programs)
    # gives a flight that cannot turn four times: a message, not a traceback.
    argv = ["--vx", "-5.5", "--vz", "-1.5", "--H", "140", "--out", str(previous_results)]
    code, line = run_main(somersault.main, argv, capsys)
    assert code == 2
    assert "angular momentum is too small for 4.0 rotations" in line or "too short" in line
    assert "push-off must give more" in line
    assert_untouched(previous_results)


def test_somersault_runs_the_push_off_file_from_its_own_touchdown(previous_results, tmp_path,
                                                                    capsys):  # fmt: skip
    # The packaged programs with the touchdown of the test above, as a parameter file: run
    # from the file's touchdown (not the default one, from which the same programs turn
    # four times), the flight again cannot turn; a file that is none is one line too.
    import json

    from drakesynth.studies.push_off_programs import SHOWCASE_PUSH_OFF

    data = json.loads(SHOWCASE_PUSH_OFF.read_text())
    data["touchdown"] = {"v_x": -5.5, "v_z": -1.5, "H_back": 140.0,
                         "foot_pitch": data["parameters"]["touchdown.foot_pitch"]}  # fmt: skip
    path = tmp_path / "push_off_parameters.json"
    path.write_text(json.dumps(data))
    argv = ["--push-off-programs", str(path), "--out", str(previous_results)]
    code, line = run_main(somersault.main, argv, capsys)
    assert code == 2 and "push-off must give more" in line
    assert_untouched(previous_results)
    path.write_text("{}")
    code, line = run_main(somersault.main, argv, capsys)
    assert code == 2 and f"--push-off-programs: {path} is not a" in line


def test_somersault_rejects_non_finite_and_negative_rotations(tmp_path, capsys):
    code, line = run_main(somersault.main, ["--rotations", "-1", "--out", str(tmp_path)], capsys)
    assert code == 2 and "--rotations must be positive" in line
    code, line = run_main(somersault.main, ["--H", "nan", "--out", str(tmp_path)], capsys)
    assert code == 2 and "finite" in line


def test_flight_too_short_to_tuck(previous_results, capsys):
    argv = ["--vz", "0.8", "--H", "85", "--out", str(previous_results)]
    code, line = run_main(flight.main, argv, capsys)
    assert code == 2 and "too short to tuck" in line and "more height" in line
    assert_untouched(previous_results)


def test_flight_with_too_little_momentum(previous_results, capsys):
    argv = ["--vz", "5", "--H", "20", "--out", str(previous_results)]
    code, line = run_main(flight.main, argv, capsys)
    assert code == 2 and "too small for 4.0 rotations" in line
    assert_untouched(previous_results)


def test_incompatibility_budget_spent(previous_results, capsys):
    argv = ["--max-wall", "0.05", "--out", str(previous_results)]
    code, line = run_main(incompatibility.main, argv, capsys)
    assert code == 2 and "budget spent" in line
    assert_untouched(previous_results)


@pytest.mark.parametrize("script", [somersault, flight, incompatibility, model_figure])
def test_out_that_is_a_file(script, tmp_path, capsys):
    a_file = tmp_path / "a_file"
    a_file.write_text("not a folder")
    code, line = run_main(script.main, ["--out", str(a_file)], capsys)
    assert code == 2 and "is a file, not a folder" in line
    assert a_file.read_text() == "not a folder"


def test_model_command_into_a_missing_folder(tmp_path, capsys):
    out = tmp_path / "missing" / "folder" / "x.sdf"
    code, line = run_main(model_main, ["--out", str(out)], capsys)
    assert code == 2 and "does not exist; create it first" in line
    assert not out.parent.exists()


@pytest.mark.parametrize(
    "argv, text",
    [
        (["--mass", "1e6"], "outside [20, 250] kg"),
        (["--mass", "25", "--stature", "2.4"], "body-mass index"),
        (["--stature", "170"], "give it in metres"),
    ],
)
def test_model_command_rejects_an_inhuman_subject(argv, text, tmp_path, capsys):
    out = tmp_path / "x.sdf"
    code, line = run_main(model_main, [*argv, "--out", str(out)], capsys)
    assert code == 2 and text in line
    assert not out.exists()
