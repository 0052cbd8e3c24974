"""Flight trajectory optimisation (drakesynth.optimize): a short horizon solved from the eq. (8)
synthesis, checked against the plant; infeasible goals reported with constraint names."""

import json

import numpy as np
import pytest

from drakesynth.optimize.flight_guess import guess_from_run
from drakesynth.optimize.flight_ocp import (
    FlightGoal,
    FlightInfeasible,
    FlightOcpConfig,
    joint_ranges,
)
from drakesynth.optimize.flight_plant import make_flight_plants
from drakesynth.optimize.flight_study import optimise_flight, rigid_takeoff, synthesise
from drakesynth.phases.flight import FlightConfig

HORIZON = FlightGoal(horizon=0.25, landing_tolerance=0.05, upright_tolerance_deg=2.0)


def test_take_off_state_keeps_the_flight_invariants(short_flight):
    x0, _ = short_flight
    plants = make_flight_plants()
    x = plants.to_flight(x0)
    full, fc = plants.full, plants.full.CreateDefaultContext()
    plant, c = plants.plant, plants.plant.CreateDefaultContext()
    full.SetPositionsAndVelocities(fc, x0)
    plant.SetPositionsAndVelocities(c, x)
    p_f, p_w = full.CalcCenterOfMassPositionInWorld(fc), plant.CalcCenterOfMassPositionInWorld(c)
    np.testing.assert_allclose(p_w, p_f, atol=1e-12)
    np.testing.assert_allclose(
        plant.CalcCenterOfMassTranslationalVelocityInWorld(c),
        full.CalcCenterOfMassTranslationalVelocityInWorld(fc),
        atol=1e-12,
    )
    H_f = full.CalcSpatialMomentumInWorldAboutPoint(fc, p_f).rotational()[1]
    H_w = plant.CalcSpatialMomentumInWorldAboutPoint(c, p_w).rotational()[1]
    assert H_w == pytest.approx(H_f, rel=1e-12)


def test_short_horizon_converges_from_the_synthesis_and_holds_against_the_plant(short_flight):
    x0, run = short_flight
    config = FlightOcpConfig(knots=7, torque_scale=5.0)
    study = optimise_flight(x0, 0.0, HORIZON, config, run=run, progress=None)
    sol, check, ocp = study.solution, study.check, study.ocp
    assert sol.status == "kSolutionFound"
    assert study.costs["effort"] <= study.guess_costs["effort"] * (1 + 1e-6)
    assert check["dynamics_rel_knots"] <= 1e-6
    assert check["dynamics_rel_midpoints"] <= 1e-6
    assert check["base_force_rel"] <= 1e-6 and check["full_model_base_force_rel"] <= 1e-6
    assert check["full_model_muscle_torque_rel"] <= 1e-6
    assert check["actuation_matrix_base_rows_zero"]
    assert np.all(sol.u <= ocp.upper + 1e-6) and np.all(sol.u >= ocp.lower - 1e-6)
    plant = study.plants.plant
    lo, hi = joint_ranges(plant, anatomical=False)
    assert np.all(sol.q >= lo - 1e-6) and np.all(sol.q <= hi + 1e-6)
    np.testing.assert_allclose(sol.q[0], study.plants.to_flight(x0)[: plant.num_positions()])
    assert sol.t[-1] - sol.t[0] == pytest.approx(0.25)


def test_goal_outside_the_joint_range_is_named(short_flight):
    x0, run = short_flight
    plant = make_flight_plants().plant
    knee_max = joint_ranges(plant)[1][plant.GetJointByName("knee").position_start()]
    goal = FlightGoal(rotations=1, landing={"knee": knee_max + 1.0}, landing_tolerance=0.05)
    config = FlightOcpConfig(knots=5, anatomical_ranges=True)
    with pytest.raises(FlightInfeasible, match="landing posture: knee") as err:
        optimise_flight(x0, 0.0, goal, config, run=run, progress=None)
    assert err.value.names == ["landing posture: knee"]


def test_torques_too_weak_end_in_a_report_naming_drakes_violated_constraints(short_flight):
    x0, run = short_flight
    config = FlightOcpConfig(knots=7, torque_scale=0.05, max_iterations=15)
    with pytest.raises(FlightInfeasible, match="knot dynamics") as err:
        optimise_flight(x0, 0.0, HORIZON, config, run=run, progress=None)
    assert err.value.status != "kSolutionFound"
    assert any(n.startswith("collocation@") for n in err.value.names)
    # one readable line: the kinds grouped with their knot counts, and what to change
    message = str(err.value)
    assert "\n" not in message and "--torque-scale" in message
    assert "collocation at " in message and "collocation@" not in message


def test_violation_summary_groups_knots_by_kind():
    from drakesynth.optimize.flight_goal import violation_summary

    names = [
        "collocation@3",
        "collocation@0",
        "knot dynamics@7",
        "landing: feet at platform height",
    ]
    assert violation_summary(names) == (
        "collocation at 2 knots (0-3), knot dynamics at 1 knot (7), "
        "landing: feet at platform height"
    )
    assert violation_summary([]).startswith("none reported")


def test_bad_config_is_named():
    with pytest.raises(ValueError, match="knots must be >= 3"):
        FlightOcpConfig(knots=2)
    with pytest.raises(ValueError, match="refinements must be >= 0"):
        FlightOcpConfig(refinements=-1)
    with pytest.raises(ValueError, match="solver must be"):
        FlightOcpConfig(solver="gurobi")


@pytest.mark.slow  # about 25 s alone (synthesis, solve, the main job's figures), 55 s under load
def test_script_smoke_writes_the_main_job_layout(tmp_path, capsys):
    import json

    from drakesynth.studies.flight_programs import read_programs
    from systems.optimize_flight import main

    out, programs = tmp_path / "opt", tmp_path / "programs.json"
    main(
        ["--out", str(out), "--vz", "4", "--H", "40", "--rotations", "1", "--t-open", "0.4",
         "--horizon", "0.2", "--knots", "5", "--torque-scale", "5", "--continuation",
         "--landing-tolerance", "0.05", "--upright-tolerance", "2", "--no-replay",
         "--save-programs", str(programs)]
    )  # fmt: skip
    summary = json.loads((out / "summary.json").read_text())
    # the solution's programs pass the checks (measured) and record what the summary says
    assert programs.exists(), capsys.readouterr().out
    info = read_programs(programs)[2]
    for key in ("solver", "status", "torque_scale", "rotations"):
        assert info[key] == summary[key], key
    assert info["peak_torque_ratio_optimised"] == summary["peak_torque_ratio_optimised"]
    assert info["checks"]["saved"] and info["tuck"] is None
    assert summary["status"] == "kSolutionFound" and summary["knots"] == 5
    assert summary["plant_check"]["dynamics_rel_midpoints"] <= 1e-6
    data = np.load(out / "motion.npz")
    assert data["q"].shape == (9, 16) and data["tau"].shape == (9, 13)
    assert (out / "figures" / "torques_synthesised_vs_optimised.png").is_file()


def test_script_bad_input_is_one_line_and_exit_2(capsys, tmp_path):
    from systems.optimize_flight import main

    with pytest.raises(SystemExit) as err:
        main(["--vz", "-1"])
    assert err.value.code == 2
    assert "--vz must be a positive take-off velocity" in capsys.readouterr().err
    with pytest.raises(SystemExit) as err:
        main(["--takeoff", "nowhere/motion.npz"])
    assert err.value.code == 2 and "give the motion.npz a study wrote" in capsys.readouterr().err
    with pytest.raises(SystemExit) as err:
        main(["--power-limit", "-5"])
    assert (
        err.value.code == 2 and "--power-limit must be a positive power" in capsys.readouterr().err
    )
    with pytest.raises(SystemExit) as err:
        main(["--vz", "6", "--power-limit", "9000", "--power-continuation", "5000"])
    assert err.value.code == 2 and "power_continuation must list power limits above" in (
        capsys.readouterr().err
    )
    with pytest.raises(SystemExit) as err:
        main(["--warm-programs", "nowhere.json"])
    assert err.value.code == 2 and "--warm-programs nowhere.json: no such file" in (
        capsys.readouterr().err
    )
    (tmp_path / "a_file").write_text("")
    with pytest.raises(SystemExit) as err:  # refused before the optimisation, not after
        main(["--vz", "6", "--out", str(tmp_path / "a_file")])
    assert err.value.code == 2 and "is a file, not a folder" in capsys.readouterr().err
    with pytest.raises(SystemExit) as err:
        main(["--landing-rate", "-2"])
    assert err.value.code == 2 and "--landing-rate must be a rate >= 0" in capsys.readouterr().err
    for tuck, message in ((["10", "45", "2"], "--tuck ends at knot 45; the flight has --knots 41"),
                          (["10", "30", "3"], "FlightGoal.tuck must be"),
                          (["10", "30"], "--tuck takes FIRST LAST KNEE [HIP], got 2"),
                          (["5"], "--tuck takes FIRST LAST KNEE [HIP], got 1")):  # fmt: skip
        with pytest.raises(SystemExit) as err:
            main(["--vz", "6", "--tuck", *tuck])
        assert err.value.code == 2 and message in capsys.readouterr().err


@pytest.mark.parametrize("grip", [False, True])
def test_transcription_jacobians_match_finite_differences(grip):
    from pydrake.autodiffutils import ExtractGradient, InitializeAutoDiff

    from drakesynth.optimize.flight_constraints import FeetDescending
    from drakesynth.optimize.flight_invariants import KnotInvariants, MidpointInvariants
    from drakesynth.optimize.flight_transcription import (
        InverseDynamics,
        KnotDynamics,
        PointPair,
        SegmentCollocation,
    )

    plant = make_flight_plants().plant
    pair = PointPair("hand", np.array([0, 0, -0.09]), "shank", np.array([0, 0, 0.25]))
    dyn = InverseDynamics(plant, pair)
    rng = np.random.default_rng(3)
    w = 3 * 12 + 9
    x0 = rng.normal(size=24)
    g = 2 if grip else 0
    for f, n in (
        (KnotDynamics(dyn, 10.0, grip), w + g),
        (SegmentCollocation(dyn, 20, 10.0, 1.0, grip), 2 * w + 1 + g),
        (SegmentCollocation(dyn, 20, 10.0, 1.0, grip, rows=[2, 5, 20]), 2 * w + 1 + g),
        (KnotInvariants(plant, x0, 3, 10), 25),  # [q, v, T]
        (MidpointInvariants(plant, x0, 3, 10), 73),  # [q0, v0, a0, q1, v1, a1, T]
        (FeetDescending(plant), 24),  # [q, v]
    ):
        z = rng.normal(size=n)
        if n > 2 * w:
            z[2 * w] = 1.2  # the duration T
        if n in (25, 73):
            z[-1] = 0.8
        J = ExtractGradient(f(InitializeAutoDiff(z)[:, 0]))
        fd = np.empty_like(J)
        for i in range(len(z)):
            e = np.zeros(len(z))
            e[i] = 1e-6
            fd[:, i] = (f(z + e) - f(z - e)) / 2e-6
        np.testing.assert_allclose(J, fd, atol=1e-4 * np.abs(fd).max())


def test_midpoint_invariants_are_the_knot_invariants_at_the_hermite_simpson_midpoint():
    from drakesynth.optimize.flight_invariants import KnotInvariants, MidpointInvariants

    plant = make_flight_plants().plant
    rng = np.random.default_rng(5)
    x0 = rng.normal(size=24)
    q0, q1, v0, v1, a0, a1 = (rng.normal(size=12) for _ in range(6))
    T, n, k = 0.9, 10, 4
    h = T / n
    q_c, v_c = 0.5 * (q0 + q1) + h / 8 * (v0 - v1), 0.5 * (v0 + v1) + h / 8 * (a0 - a1)
    # t_c = (k + 1/2) h: the knot rows of knot 2k + 1 of 2n intervals
    expected = KnotInvariants(plant, x0, 2 * k + 1, 2 * n)(np.r_[q_c, v_c, T])
    got = MidpointInvariants(plant, x0, k, n)(np.r_[q0, v0, a0, q1, v1, a1, T])
    np.testing.assert_allclose(got, expected, rtol=1e-12)
    assert not np.allclose(got, KnotInvariants(plant, x0, k + 1, n)(np.r_[q1, v1, T]))


@pytest.mark.slow  # 326 IPOPT iterations: about 30 s alone, 76 s under load
def test_midpoint_invariants_hold_in_the_solution(short_flight):
    """Without them the short horizon's solution leaves its midpoints 0.22 (scaled rows: 2 cm,
    0.2 m/s or 2 kg m^2/s) off the flight's first integrals (measured); with them 2e-9."""
    from drakesynth.optimize.flight_invariants import MidpointInvariants

    x0, run = short_flight
    config = FlightOcpConfig(knots=7, torque_scale=5.0, midpoint_invariants=True)
    study = optimise_flight(x0, 0.0, HORIZON, config, run=run, progress=None)
    sol, plants = study.solution, study.plants
    n, T = len(sol.t) - 1, sol.t[-1] - sol.t[0]
    x = plants.to_flight(x0)
    for k in range(n):
        z = np.r_[sol.q[k], sol.v[k], sol.a[k], sol.q[k + 1], sol.v[k + 1], sol.a[k + 1], T]
        np.testing.assert_allclose(MidpointInvariants(plants.plant, x, k, n)(z), 0.0, atol=1e-6)
    assert study.check["dynamics_rel_knots"] <= 1e-6


@pytest.mark.slow  # about 11 s under load
def test_grip_holds_hand_on_shank_and_its_force_enters_the_dynamics(short_flight):
    from drakesynth.optimize.flight_transcription import InverseDynamics

    x0, run = short_flight
    config = FlightOcpConfig(knots=7, torque_scale=5.0, grip=(4, 5), max_iterations=150)
    study = optimise_flight(x0, 0.0, HORIZON, config, run=run, progress=None)
    sol = study.solution
    dyn = InverseDynamics(study.plants.plant, sol.grip_pair)
    for k in (4, 5):
        np.testing.assert_allclose(dyn.gap(sol.q[k])[0], 0.0, atol=1e-8)
    assert np.abs(sol.lam[4:6]).max() > 10.0  # a real force (N), not an idle multiplier
    assert np.all(sol.lam[[0, 1, 2, 3, 6]] == 0.0)
    assert study.check["dynamics_rel_midpoints"] <= 1e-6
    assert study.check["full_model_base_force_rel"] <= 1e-6


def test_continuation_must_descend_to_the_torque_scale():
    assert FlightOcpConfig(torque_scale=2.0, continuation=(100, 10)).continuation == (100.0, 10.0)
    with pytest.raises(ValueError, match="largest first"):
        FlightOcpConfig(torque_scale=2.0, continuation=(10, 100))
    with pytest.raises(ValueError, match="above torque_scale"):
        FlightOcpConfig(torque_scale=2.0, continuation=(100, 1.5))


def test_continuation_ends_at_the_torque_scale_within_its_bounds(short_flight):
    x0, run = short_flight
    config = FlightOcpConfig(knots=7, torque_scale=3.0, continuation=(20.0,))
    messages = []
    study = optimise_flight(x0, 0.0, HORIZON, config, run=run, progress=messages.append)
    sol, ocp = study.solution, study.ocp
    assert any("continuation: solving at 20 x" in m for m in messages)
    assert [s[0] for s in study.stages] == [20.0, 3.0]
    assert sol.status == "kSolutionFound" and ocp.config.torque_scale == 3.0
    assert np.all(sol.u <= ocp.upper + 1e-6) and np.all(sol.u >= ocp.lower - 1e-6)
    assert study.check["dynamics_rel_midpoints"] <= 1e-6


def test_the_invariant_check_passes_a_synthesised_flight_and_catches_a_stretched_one(
    short_flight,
):
    """The check every saved stage must pass: the eq. (8) flight (exact physics) keeps the CoM
    on its parabola and H constant; the same knots on a clock stretched by 20 % (a flight
    longer than its parabola allows, as the escaping solutions were) do not."""
    from drakesynth.optimize.flight_check import invariant_violation

    _, run = short_flight
    plants = make_flight_plants()
    guess = guess_from_run(plants, run)
    ok = invariant_violation(plants.plant, guess.t, guess.q, guess.v)
    # measured 0.23 mm and 7e-5: the welded plant holds the foot arch at rest where the
    # synthesis relaxes it (drakesynth.optimize.flight_plant.to_flight)
    assert ok["com_off_parabola_m"] < 1e-3 and ok["H_change_rel"] < 1e-3, ok
    t = guess.t[0] + 1.2 * (guess.t - guess.t[0])
    bad = invariant_violation(plants.plant, t, guess.q, guess.v)
    assert bad["com_off_parabola_m"] > 0.1, bad


def test_programs_of_a_solution_that_breaks_the_invariants_are_not_written(short_flight, tmp_path):
    from types import SimpleNamespace

    from drakesynth.optimize.flight_check import keeps_invariants
    from drakesynth.studies.flight_programs import ARCH_RELAX, read_arch_relax, read_programs
    from drakesynth.studies.flight_programs_check import (
        ARCH_RELAX_CHOICES,
        save_solution_programs,
    )

    x0, run = short_flight
    plants = make_flight_plants()
    g = guess_from_run(plants, run)
    sol = SimpleNamespace(t=g.t, q=g.q, v=g.v, a=g.a, lam=np.zeros((len(g.t), 2)),
                          lam_c=np.zeros((len(g.t) - 1, 2)), grip_pair=None)  # fmt: skip
    # the synthesised (hand-set) tuck as a "solution" at a scale its torques stay within
    good = save_solution_programs(tmp_path / "good.json", plants, sol, x0, {"torque_scale": 100.0})
    assert good["saved"] and keeps_invariants(good), good
    assert read_programs(tmp_path / "good.json")[2]["torque_scale"] == 100
    # the arch relaxation time written is the tried one with the least synthesised peak
    tried = good["arch_relax_tried"]
    assert set(tried) == {f"{r:g}" for r in ARCH_RELAX_CHOICES}
    assert good["peak_ratio_synthesis"] == min(ratio for ratio, _ in tried.values())
    assert read_arch_relax(tmp_path / "good.json") == good["arch_relax_s"]
    data = json.loads((tmp_path / "good.json").read_text())
    del data["arch_relax"]  # a file written before the time was stored: the default
    (tmp_path / "old.json").write_text(json.dumps(data))
    assert read_arch_relax(tmp_path / "old.json") == ARCH_RELAX
    # the same programs claimed at 1 x: their synthesis needs more than 1.1 x, not written
    over = save_solution_programs(tmp_path / "over.json", plants, sol, x0, {"torque_scale": 1.0})
    assert over["peak_ratio_synthesis"] > 1.1 and not over["saved"]
    assert not (tmp_path / "over.json").exists()
    sol.t = g.t[0] + 1.2 * (g.t - g.t[0])  # the same knots on a stretched clock
    bad = save_solution_programs(tmp_path / "bad.json", plants, sol, x0, {"torque_scale": 100.0})
    assert not bad["saved"] and not (tmp_path / "bad.json").exists()


def test_a_failed_stage_is_retried_after_the_geometric_mean_of_it_and_the_last_solved():
    from drakesynth.optimize.flight_study import refined_scale

    assert refined_scale(5.0, 3.5, 0, 2) == pytest.approx((5.0 * 3.5) ** 0.5)
    assert refined_scale(5.0, 3.5, 1, 2) == pytest.approx((5.0 * 3.5) ** 0.5)
    assert refined_scale(5.0, 3.5, 2, 2) is None  # the refinements in a row used up
    assert refined_scale(None, 3.5, 0, 2) is None  # nothing solved yet: nothing between
    assert refined_scale(3.6, 3.5, 0, 2) is None  # within 5 %: no smaller step left
    assert refined_scale(5.0, 3.5, 0, 0) is None  # off by default


def test_refinement_retries_a_failed_final_solve_and_reports_each_attempt(short_flight):
    """A real OCP: 20 x takes 28 IPOPT iterations and 20 x -> 3 x 213 (measured), so with 40
    the final solve stops; with refinements the study tries 7.75 x and then 12.4 x (each also
    past 40 iterations here), says so, and fails with the stages it solved. (On this small
    problem a smaller step does not take fewer iterations: 20 -> 7.75 x took 252.)"""
    x0, run = short_flight
    config = FlightOcpConfig(knots=7, torque_scale=3.0, continuation=(20.0,), max_iterations=40,
                             refinements=2)  # fmt: skip
    messages = []
    with pytest.raises(FlightInfeasible) as err:
        optimise_flight(x0, 0.0, HORIZON, config, run=run, progress=messages.append)
    tried = [m for m in messages if "not solved" in m]
    assert tried == [
        "continuation: 3 x not solved (kIterationLimit); solving 7.75 x first",
        "continuation: 7.75 x not solved (kIterationLimit); solving 12.4 x first",
    ]
    assert [s[0] for s in err.value.stages] == [20.0] and err.value.reached is not None


def test_positive_power_rows_and_their_jacobian():
    from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff

    from drakesynth.optimize.flight_constraints import PositivePower

    u, w, s = np.array([100.0, -50.0]), np.array([20.0, 10.0]), np.array([1.5, 0.0])
    z = np.concatenate([u, w, s])
    np.testing.assert_allclose(PositivePower()(z), [2.0 - 1.5, -0.5])  # kW
    out = PositivePower()(InitializeAutoDiff(z))
    J = ExtractGradient(out)
    eps, fd = 1e-6, np.empty((2, 6))
    for i in range(6):
        e = np.zeros(6)
        e[i] = eps
        fd[:, i] = (PositivePower()(z + e) - PositivePower()(z - e)) / (2 * eps)
    np.testing.assert_allclose(ExtractValue(out)[:, 0], PositivePower()(z))
    np.testing.assert_allclose(J, fd, atol=1e-9)


def test_positive_power_midpoint_rows_are_hermite_simpsons_and_their_jacobian():
    from pydrake.autodiffutils import ExtractGradient, InitializeAutoDiff

    from drakesynth.optimize.flight_constraints import PositivePowerMidpoint

    rng = np.random.default_rng(3)
    u0, u1, v0, v1, a0, a1 = (rng.normal(size=2) * k for k in (100, 100, 10, 10, 200, 200))
    T, s, n = 0.9, np.array([0.4, 0.0]), 8
    z = np.concatenate([u0, u1, v0, v1, a0, a1, [T], s])
    h = T / n
    v_c = 0.5 * (v0 + v1) + h / 8 * (a0 - a1)  # the cubic Hermite of v at t + h/2
    row = PositivePowerMidpoint(n)
    np.testing.assert_allclose(row(z), 0.5 * (u0 + u1) * v_c / 1000.0 - s)  # kW
    J = ExtractGradient(row(InitializeAutoDiff(z)))
    eps, fd = 1e-6, np.empty((2, len(z)))
    for i in range(len(z)):
        e = np.zeros(len(z))
        e[i] = eps
        fd[:, i] = (row(z + e) - row(z - e)) / (2 * eps)
    np.testing.assert_allclose(J, fd, atol=1e-8)


def test_power_continuation_is_checked_and_refined_between_power_limits():
    import dataclasses

    from drakesynth.optimize.flight_study import refined_stage

    for bad in [
        dict(power_continuation=(20e3,)),  # no power_limit_w
        dict(power_limit_w=9e3, power_continuation=(8e3,)),  # below the limit
        dict(power_limit_w=9e3, power_continuation=(10e3, 20e3)),
    ]:  # not descending
        with pytest.raises(ValueError, match="power_continuation must list power limits"):
            FlightOcpConfig(**bad)
    last = FlightOcpConfig(torque_scale=3.5, power_limit_w=14e3)
    failed = dataclasses.replace(last, power_limit_w=10e3)
    step = refined_stage(last, failed, 0, 2)
    assert step == pytest.approx(dict(torque_scale=3.5, power_limit_w=(14e3 * 10e3) ** 0.5))
    down = dataclasses.replace(last, torque_scale=2.5)  # a torque step keeps its power limit
    assert refined_stage(last, down, 0, 2) == pytest.approx(
        dict(torque_scale=(3.5 * 2.5) ** 0.5, power_limit_w=14e3)
    )
    assert refined_stage(None, failed, 0, 2) is None
    assert refined_stage(last, failed, 2, 2) is None  # the refinements in a row used up


def test_range_margin_moves_every_finite_hinge_bound_inwards(short_flight):
    from drakesynth.optimize.flight_ocp import FlightOcp

    x0, run = short_flight
    plants = make_flight_plants()
    guess = guess_from_run(plants, run)
    lo, hi = joint_ranges(plants.plant, anatomical=True)
    bounds = {}
    for margin in (0.0, 0.03):
        config = FlightOcpConfig(knots=5, anatomical_ranges=True, range_margin=margin)
        ocp = FlightOcp(plants, plants.to_flight(x0), FlightGoal(rotations=1), config, guess)
        (box,) = [b for b in ocp.prog.bounding_box_constraints()
                  if b.evaluator().get_description() == "joint range@2"]  # fmt: skip
        bounds[margin] = box.evaluator().lower_bound(), box.evaluator().upper_bound()
    q0 = plants.to_flight(x0)[: plants.plant.num_positions()]
    inside = np.isfinite(lo) & (lo + 0.03 <= q0) & (q0 <= hi - 0.03)  # not widened to q0
    assert inside.sum() >= 6
    np.testing.assert_allclose(bounds[0.03][0][inside], lo[inside] + 0.03)
    np.testing.assert_allclose(bounds[0.03][1][inside], hi[inside] - 0.03)
    np.testing.assert_allclose(bounds[0.0][0][inside], lo[inside])
    assert np.isinf(bounds[0.03][0][~np.isfinite(lo)]).all()  # the base stays free
    with pytest.raises(ValueError, match="range_margin must be in"):
        FlightOcpConfig(range_margin=-0.1)


def test_landing_rate_bounds_every_hinge_rate_at_the_landing():
    """One rotation to a landing: free, the hinges land at up to 33 rad/s (measured); with
    FlightGoal.landing_rate = 1 rad/s every muscular hinge's final rate is within it."""
    x0 = rigid_takeoff(v_z=4.0, H=40.0, v_x=-0.3)
    run = synthesise(x0, 0.0, FlightConfig(rotations=1, sample_period=0.01), progress=None)
    goal = FlightGoal(rotations=1, landing_rate=1.0)
    study = optimise_flight(x0, 0.0, goal, FlightOcpConfig(knots=9, torque_scale=5.0), run=run,
                            progress=None)  # fmt: skip
    rates = study.solution.v[-1, study.plants.actuated_v]
    assert len(rates) == 9 and np.all(np.abs(rates) <= 1.0 + 1e-6)
    assert study.check["dynamics_rel_knots"] <= 1e-6
    with pytest.raises(ValueError, match="landing_rate must be a rate >= 0"):
        FlightGoal(landing_rate=-1.0)


def test_tuck_bounds_the_knee_and_hip_over_its_knots_only(short_flight):
    from drakesynth.optimize.flight_ocp import FlightOcp

    x0, run = short_flight
    plants = make_flight_plants()
    guess = guess_from_run(plants, run)
    knee = plants.plant.GetJointByName("knee").position_start()
    config = FlightOcpConfig(knots=5, anatomical_ranges=True)
    ocp = FlightOcp(plants, plants.to_flight(x0), FlightGoal(rotations=1, tuck=(1, 3, 1.5)),
                    config, guess)  # fmt: skip
    lower = {b.evaluator().get_description(): b.evaluator().lower_bound()
             for b in ocp.prog.bounding_box_constraints()
             if b.evaluator().get_description().startswith("joint range@")}  # fmt: skip
    lo, _ = joint_ranges(plants.plant, anatomical=True)
    assert [lower[f"joint range@{k}"][knee] for k in range(5)] == [lo[knee], 1.5, 1.5, 1.5,
                                                                    lo[knee]]  # fmt: skip
    others = np.arange(len(lo)) != knee
    np.testing.assert_array_equal(lower["joint range@2"][others], lower["joint range@0"][others])
    with pytest.raises(ValueError, match="tuck ends at knot 7; the flight has 5"):
        FlightOcp(plants, plants.to_flight(x0), FlightGoal(rotations=1, tuck=(1, 7, 1.5)),
                  config, guess)  # fmt: skip
    with pytest.raises(ValueError, match=r"FlightGoal.tuck must be .* got \(3, 1, 1.5\)"):
        FlightGoal(tuck=(3, 1, 1.5))
    with pytest.raises(ValueError, match="FlightGoal.tuck must be"):
        FlightGoal(tuck=(1, 3, 3.0))
    # with a least hip flexion the hip's upper bound falls to minus it over the same knots
    hip = plants.plant.GetJointByName("hip").position_start()
    ocp = FlightOcp(plants, plants.to_flight(x0), FlightGoal(rotations=1, tuck=(1, 3, 1.5, 2.0)),
                    config, guess)  # fmt: skip
    bounds = {b.evaluator().get_description(): b.evaluator()
              for b in ocp.prog.bounding_box_constraints()
              if b.evaluator().get_description().startswith("joint range@")}  # fmt: skip
    _, hi = joint_ranges(plants.plant, anatomical=True)
    assert [bounds[f"joint range@{k}"].upper_bound()[hip] for k in range(5)] == [
        hi[hip], -2.0, -2.0, -2.0, hi[hip]]  # fmt: skip
    assert bounds["joint range@2"].lower_bound()[knee] == 1.5
    for bad in ((1, 3, 1.5, 2.7), (1, 3), (1, 3, 1.5, 2.0, 1.0)):
        with pytest.raises(ValueError, match="least hip flexion"):
            FlightGoal(tuck=bad)
