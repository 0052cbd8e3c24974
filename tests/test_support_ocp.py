"""The support optimisation (drakesynth.optimize.support_ocp): the platform's force as a decision
variable, checked against a static equilibrium computed independently, and its errors."""

import numpy as np
import pytest
from pydrake.multibody.tree import JacobianWrtVariable

from drakesynth.optimize.flight_guess import Guess
from drakesynth.optimize.flight_plant import make_flight_plants
from drakesynth.optimize.support_ocp import SupportGoal, SupportOcp, SupportOcpConfig

G = 9.81


@pytest.fixture(scope="module")
def plants():
    return make_flight_plants()


def on_the_balls_of_the_feet(plants, ankle=0.35):
    """A welded state at rest standing on the metatarsal point at the origin, every hinge at
    zero but the ankle, the foot pitched so that the CoM is straight above that point."""
    plant = plants.plant
    ctx = plant.CreateDefaultContext()
    frame = plant.GetFrameByName("contact_metatarsal_medial")
    base = plant.GetJointByName("base").position_start()
    q = np.zeros(plants.nq)
    q[plant.GetJointByName("ankle").position_start()] = ankle

    def offset(pitch):
        q[base + 2] = pitch
        q[base : base + 2] = 0.0
        plant.SetPositions(ctx, q)
        p = frame.CalcPoseInWorld(ctx).translation()
        q[base : base + 2] = -p[[0, 2]]
        plant.SetPositions(ctx, q)
        return plant.CalcCenterOfMassPositionInWorld(ctx)[0]

    lo, hi = -1.0, 1.0  # bisection on the foot pitch
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if np.sign(offset(mid)) == np.sign(offset(lo)) else (lo, mid)
    offset(0.5 * (lo + hi))
    return np.r_[q, np.zeros(plant.num_velocities())]


def static_torques(plants, x):
    """u and the contact force f (x, z) of the static equilibrium -tau_g = B u + G^T f."""
    plant = plants.plant
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, x[: plants.nq])
    frame = plant.GetFrameByName("contact_metatarsal_medial")
    W = plant.world_frame()
    Gc = plant.CalcJacobianTranslationalVelocity(
        ctx, JacobianWrtVariable.kV, frame, np.zeros(3), W, W
    )[[0, 2]]
    rhs = -plant.CalcGravityGeneralizedForces(ctx)
    A = np.hstack([plant.MakeActuationMatrix(), Gc.T])
    sol, *_ = np.linalg.lstsq(A, rhs, rcond=None)
    assert np.allclose(A @ sol, rhs, atol=1e-8)  # the CoM is above the point: consistent
    nu = plant.num_actuators()
    return sol[:nu], sol[nu:]


def static_program(plants, x, u, f, N=5, T=0.1, **goal):
    """The support program of a static hold at x, its guess the equilibrium (u, f); ``goal``
    more SupportGoal fields."""
    nq, nv = plants.nq, plants.plant.num_velocities()
    guess = Guess(np.linspace(0.0, T, N), np.tile(x[:nq], (N, 1)), np.zeros((N, nv)),
                  np.zeros((N, nv)), np.tile(u, (N, 1)))  # fmt: skip
    goal = SupportGoal(v_cm_touchdown=(0.0, 0.0), H_touchdown=0.0, takeoff_state=x,
                       touchdown_posture=x[:nq], force_free_takeoff=False, **goal)  # fmt: skip
    config = SupportOcpConfig(knots=N, duration_bounds=(T, T), anatomical_ranges=False)
    return SupportOcp(plants, goal, config, guess, np.tile(f, (N, 1)))


def violations(ocp) -> dict:
    """description -> largest violation of the program's constraints at its initial guess."""
    prog = ocp.prog
    z = prog.GetInitialGuess(prog.decision_variables())
    out = {}
    for binding in prog.GetAllConstraints():
        e, value = binding.evaluator(), prog.EvalBinding(binding, z)
        worst = np.max(np.maximum(e.lower_bound() - value, value - e.upper_bound()), initial=0.0)
        name = e.get_description().split("@")[0]
        out[name] = max(out.get(name, 0.0), float(worst))
    return out


def test_the_static_equilibrium_satisfies_every_constraint_and_its_mirror_does_not(plants):
    """The equilibrium computed apart (least squares on -tau_g = B u + G^T f) is a solution of
    the transcription; the same torques with the force pulling instead break the dynamics and
    the unilateral contact, and a force short of the weight breaks the momentum theorem."""
    x = on_the_balls_of_the_feet(plants)
    u, f = static_torques(plants, x)
    m = plants.plant.CalcTotalMass(plants.plant.CreateDefaultContext())
    assert f == pytest.approx([0.0, m * G], abs=1e-6)
    ok = violations(static_program(plants, x, u, f))
    assert max(ok.values()) < 1e-9, ok
    mirror = violations(static_program(plants, x, u, -f))
    assert mirror["knot dynamics"] > 100.0  # scaled rows of 10 N m: the weight's moments
    # the force variables are kN (support_ocp.InKilonewtons); before the take-off knot the
    # normal force must also hold 0.1 body weights (SupportGoal.hold_force_bw)
    assert mirror["contact force unilateral, in the friction cone"] == pytest.approx(
        1.1 * m * G / 1e3
    )
    short = violations(static_program(plants, x, u, 0.9 * f))
    # the CoM's velocity row: -0.1 g T over the interval (0.025 s) in rows of 1 m/s
    assert short["momentum theorems"] == pytest.approx(0.1 * G * 0.025, rel=1e-6)


def test_snopt_solves_the_static_hold_and_logs_its_major_iterations(plants):
    """SNOPT started at the equilibrium ends on a solution that still holds the weight, and its
    print file is read back: one merit value per major iteration (through Drake, SNOPT's own
    "Print file" key left the file empty, measured, and no iteration was ever reported)."""
    x = on_the_balls_of_the_feet(plants)
    u, f = static_torques(plants, x)
    ocp = static_program(plants, x, u, f)
    ocp.config.max_iterations = 50
    sol = ocp.solve(progress=None)
    assert sol.status == "kSolutionFound"
    assert sol.iterations >= 1 and len(sol.history) == sol.iterations
    assert np.all(np.isfinite(sol.history))
    m = plants.plant.CalcTotalMass(plants.plant.CreateDefaultContext())
    assert sol.lam[:, 1] == pytest.approx(np.full(len(sol.lam), m * G), rel=1e-6)


def test_the_contact_is_held_until_the_last_interval_and_free_at_take_off(plants):
    """The normal force's lower bound [kN]: 0.1 m g at knots 0..N-2 and midpoints 0..N-3, zero
    at the last midpoint and the take-off knot."""
    x = on_the_balls_of_the_feet(plants)
    u, f = static_torques(plants, x)
    ocp = static_program(plants, x, u, f)
    m = plants.plant.CalcTotalMass(plants.plant.CreateDefaultContext())
    lower = {}
    for binding in ocp.prog.linear_constraints():
        name = binding.evaluator().get_description()
        if name.startswith("contact force unilateral"):
            lower[name.split("cone")[1]] = binding.evaluator().lower_bound()[0]
    hold = 0.1 * m * G / 1e3
    assert lower == pytest.approx({"@0": hold, "@1": hold, "@2": hold, "@3": hold, "@4": 0.0,
                                   " midpoint@0": hold, " midpoint@1": hold,
                                   " midpoint@2": hold, " midpoint@3": 0.0}, rel=1e-9)  # fmt: skip


def test_a_log_file_kept_holds_one_solve_so_each_history_is_its_own(plants, tmp_path):
    """SNOPT appends to its print file: two solves into one log_file must each report their
    own iterations, not the sum."""
    x = on_the_balls_of_the_feet(plants)
    u, f = static_torques(plants, x)
    counts = []
    for _ in range(2):
        ocp = static_program(plants, x, u, f)
        ocp.config.log_file = str(tmp_path / "snopt.log")
        counts.append(ocp.solve(progress=None).iterations)
    assert counts[0] >= 1 and counts[1] == counts[0]
    assert (tmp_path / "snopt.log").read_text().count("S N O P T") == 1  # the last solve only


def test_a_take_off_velocity_range_replaces_the_targets_horizontal_velocity_only(plants):
    """``takeoff_vx``: the hold (v_x = 0 at take-off) meets a range holding 0 and misses one
    0.5-1 m/s by 0.5 m/s (rows of 1 m/s); the vertical velocity and H stay the target's."""
    x = on_the_balls_of_the_feet(plants)
    u, f = static_torques(plants, x)
    row = "take-off: CoM velocity and momentum"
    assert violations(static_program(plants, x, u, f, takeoff_vx=(-0.1, 0.1)))[row] < 1e-9
    far = static_program(plants, x, u, f, takeoff_vx=(0.5, 1.0))
    assert violations(far)[row] == pytest.approx(0.5, abs=1e-9)
    (end,) = [b for b in far.prog.GetAllConstraints() if b.evaluator().get_description() == row]
    lo, hi = end.evaluator().lower_bound(), end.evaluator().upper_bound()
    assert (lo[0], hi[0]) == (0.5, 1.0)
    assert lo[1:] == pytest.approx([-0.02, -0.05]) and hi[1:] == pytest.approx([0.02, 0.05])


def test_a_momentum_that_never_rises_is_held_over_every_interval(plants):
    """MomentumFalls is H_back(k) - H_back(k+1) in rows of 10 kg m^2/s: a pitch rate of
    2 rad/s about the CoM (the hold at rest otherwise) gives H_back = 2 I; held >= 0 at
    every interval of the program, which the static hold (H = 0 throughout) meets."""
    from drakesynth.optimize.support_constraints import CentroidalVelocity, MomentumFalls

    x = on_the_balls_of_the_feet(plants)
    nq = plants.nq
    turning = x.copy()
    turning[nq + plants.plant.GetJointByName("base").velocity_start() + 2] = 2.0
    H = 10 * CentroidalVelocity(plants.plant).value(turning[:nq], turning[nq:])[2]
    assert H > 2.0 * 8.0  # 2 rad/s times the standing inertia (about 10 kg m^2)
    falls = MomentumFalls(plants.plant)
    assert falls(np.r_[turning, x]) == pytest.approx([H / 10.0], rel=1e-12)
    assert falls(np.r_[x, turning]) == pytest.approx([-H / 10.0], rel=1e-12)
    u, f = static_torques(plants, x)
    held = static_program(plants, x, u, f, H_never_rises=True)
    assert violations(held)["momentum never rises"] < 1e-12
    # the hold turning at knot 3 only: H rises over interval 2 (violated by H) and falls over 3
    prog = held.prog
    prog.SetInitialGuess(held.v[3, plants.plant.GetJointByName("base").velocity_start() + 2], 2.0)
    z = prog.GetInitialGuess(prog.decision_variables())
    rows = {b.evaluator().get_description(): b for b in prog.GetAllConstraints()
            if b.evaluator().get_description().startswith("momentum never rises@")}  # fmt: skip
    assert sorted(rows) == [f"momentum never rises@{k}" for k in range(4)]  # 5 knots
    values = [prog.EvalBinding(rows[f"momentum never rises@{k}"], z)[0] for k in range(4)]
    assert values == pytest.approx([0.0, 0.0, -H / 10.0, H / 10.0], abs=1e-9)
    assert rows["momentum never rises@0"].evaluator().lower_bound() == pytest.approx([0.0])
    loose = static_program(plants, x, u, f, H_never_rises=True, H_rise_tol=5.0)
    rows = [b for b in loose.prog.GetAllConstraints()
            if b.evaluator().get_description() == "momentum never rises@0"]  # fmt: skip
    assert rows[0].evaluator().lower_bound() == pytest.approx([-0.5])  # rows of 10 kg m^2/s


def test_the_summary_states_the_goal_the_study_ran():
    from drakesynth.optimize.support_study import study_summary

    goal = SupportGoal(v_cm_touchdown=(-4.6, -0.8), H_touchdown=125.0, H_never_rises=True,
                       H_rise_tol=5.0, takeoff_vx=(-3.5, -0.5))  # fmt: skip
    summary = study_summary(goal, SupportOcpConfig(duration_bounds=(0.12, 0.2)), [], (41,))
    assert summary["touchdown"] == dict(v_cm=[-4.6, -0.8], H=125.0, H_falls=False,
                                        H_never_rises=True, H_rise_tol=5.0)  # fmt: skip
    assert summary["takeoff_vx"] == [-3.5, -0.5]
    assert summary["contact_time_bounds_s"] == [0.12, 0.2]
    assert summary["best_scale"] is None and summary["fine_knots"] == [41]
    with pytest.raises(ValueError, match="takeoff_vx: \\(lo, hi\\) with lo <= hi"):
        SupportGoal(takeoff_vx=(-0.5, -3.5))


def test_the_touchdown_the_goal_asks_for_is_a_constraint(plants):
    x = on_the_balls_of_the_feet(plants)
    guess = Guess(np.linspace(0.0, 0.1, 3), np.tile(x[: plants.nq], (3, 1)),
                  *(np.zeros((3, n)) for n in (12, 12, 9)))  # fmt: skip
    with pytest.raises(ValueError, match="knots must be at least 3"):
        SupportOcp(plants, SupportGoal(), SupportOcpConfig(knots=2), guess, np.zeros((3, 2)))
    ocp = SupportOcp(plants, SupportGoal(), SupportOcpConfig(knots=3), guess, np.zeros((3, 2)))
    names = {b.evaluator().get_description() for b in ocp.prog.GetAllConstraints()}
    assert "take-off: contact force vanished" in names
    wanted = "touchdown: CoM velocity and momentum"
    bindings = ocp.prog.GetAllConstraints()
    (touchdown,) = [b for b in bindings if b.evaluator().get_description() == wanted]
    e = touchdown.evaluator()
    assert e.lower_bound() == pytest.approx([-3.81, -0.5, 4.94])  # H in rows of 10 kg m^2/s
    assert np.array_equal(e.lower_bound(), e.upper_bound())
    at_rest = ocp.prog.EvalBinding(
        touchdown, ocp.prog.GetInitialGuess(ocp.prog.decision_variables())
    )
    assert at_rest == pytest.approx([0.0, 0.0, 0.0], abs=1e-9)  # the guess is at rest


def test_a_momentum_that_cannot_fall_is_refused_in_one_line(plants):
    from drakesynth.errors import StudyError

    x = on_the_balls_of_the_feet(plants)
    moving = x.copy()
    moving[plants.nq + plants.plant.GetJointByName("base").velocity_start() + 2] = 20.0
    from drakesynth.optimize.support_constraints import CentroidalVelocity

    H_back = (
        10 * CentroidalVelocity(plants.plant).value(moving[: plants.nq], moving[plants.nq :])[2]
    )
    assert H_back > 60.0  # a take-off above the touchdown's 49.4
    guess = Guess(np.linspace(0.0, 0.1, 3), np.tile(x[: plants.nq], (3, 1)),
                  *(np.zeros((3, n)) for n in (12, 12, 9)))  # fmt: skip
    for falls in (dict(H_falls=True), dict(H_never_rises=True)):
        goal = SupportGoal(H_touchdown=49.4, takeoff_state=moving, **falls)
        with pytest.raises(StudyError, match="give a touchdown momentum above the take-off's"):
            SupportOcp(plants, goal, SupportOcpConfig(knots=3), guess, np.zeros((3, 2)))


def differences(f, z, eps=1e-6):
    return np.array([(f(z + e) - f(z - e)) / (2 * eps) for e in np.eye(len(z)) * eps]).T


@pytest.mark.parametrize("which", ["theorems", "point motion", "momentum falls"])
def test_the_analytic_jacobians_match_central_differences(plants, which):
    from pydrake.autodiffutils import ExtractGradient, InitializeAutoDiff

    from drakesynth.optimize.support_constraints import MomentumFalls, PointMotion, contact_pair
    from drakesynth.optimize.support_theorems import MomentumTheorems

    rng = np.random.default_rng(3)
    x = on_the_balls_of_the_feet(plants)
    n = plants.nq
    knot = [x[:n] + rng.normal(0, 0.2, n), rng.normal(0, 3, n), rng.normal(0, 30, n)]
    if which == "theorems":
        other = [x[:n] + rng.normal(0, 0.2, n), rng.normal(0, 3, n), rng.normal(0, 30, n)]
        z = np.concatenate([*knot, *other, [0.2], rng.normal(0, 800, 6)])
        f = MomentumTheorems(plants.plant, (0.05, 0.0), 10)
    elif which == "momentum falls":
        z = np.concatenate([knot[0], knot[1], x[:n] + rng.normal(0, 0.2, n), rng.normal(0, 3, n)])
        f = MomentumFalls(plants.plant)
    else:
        z = np.concatenate(knot)
        f = PointMotion(plants.plant, contact_pair(plants.plant, "metatarsal_medial", (0.0, 0.0)))
    J = ExtractGradient(f(InitializeAutoDiff(z)[:, 0]))
    # measured 2e-8 at most; the smallest entries (the force columns) are about 5e-5
    assert np.abs(J - differences(f, z)).max() < 1e-7
    assert np.abs(J).max() > (0.5 if which == "momentum falls" else 1.0)  # not vacuous


def test_the_script_refuses_bad_input_in_one_line(tmp_path, capsys):
    from systems.optimize_support import main

    for argv, message in (
        (["--knots", "3"], "--knots must be at least 5"),
        (["--continuation", "2", "3"], "largest first"),
        (["--power-limit", "-5"], "--power-limit must be a positive power"),
        (["--H", "nan"], "--H must be a finite number"),
        (["--knots", "21", "--fine-knots", "13"], "--fine-knots must rise above --knots (21)"),
        (["--fine-knots", "41", "21"], "--fine-knots must rise above --knots (13)"),
        (["--start", str(tmp_path / "none.npz")], "no such file; give a support_ocp.npz"),
        (["--takeoff-vx", "-1", "-3"], "--takeoff-vx LO HI: finite, LO <= HI"),
        (["--contact-time", "0.2", "0.1"], "--contact-time LO HI: 0 < LO <= HI seconds"),
        (["--contact-time", "0", "0.1"], "--contact-time LO HI: 0 < LO <= HI seconds"),
        (["--H-rise-tol", "-1"], "--H-rise-tol must be >= 0"),
        (["--H-rise-tol", "5"], "--H-rise-tol needs --H-never-rises"),
    ):
        with pytest.raises(SystemExit) as exit_info:
            main([*argv, "--out", str(tmp_path / "out")])
        assert exit_info.value.code == 2
        assert message in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_a_written_solution_starts_another_study_and_a_foreign_file_is_named(plants, tmp_path):
    """read_start: the arrays of support_ocp.npz back as a Guess on the time since its first
    knot; a file without them, or of another model, ends in one line naming it."""
    from drakesynth.errors import StudyError
    from drakesynth.optimize.support_results import read_start

    N, nq, nv, nu = 5, plants.nq, plants.plant.num_velocities(), len(plants.tau_names)
    rng = np.random.default_rng(1)
    arrays = dict(t=np.linspace(0.3, 0.5, N), q=rng.normal(size=(N, nq)),
                  v=rng.normal(size=(N, nv)), a=rng.normal(size=(N, nv)),
                  u=rng.normal(size=(N, nu)), f_contact=rng.normal(size=(N, 2)))  # fmt: skip
    np.savez(tmp_path / "support_ocp.npz", **arrays)
    guess, lam = read_start(tmp_path / "support_ocp.npz", plants)
    assert guess.t == pytest.approx(np.linspace(0.0, 0.2, N))
    assert np.array_equal(guess.q, arrays["q"]) and np.array_equal(lam, arrays["f_contact"])
    np.savez(tmp_path / "other.npz", t=arrays["t"])
    with pytest.raises(StudyError, match="other.npz: not a support_ocp.npz"):
        read_start(tmp_path / "other.npz", plants)
    np.savez(tmp_path / "model.npz", **{**arrays, "u": arrays["u"][:, :4]})
    with pytest.raises(StudyError, match=r"model.npz: its u is \(5, 4\), this model needs"):
        read_start(tmp_path / "model.npz", plants)
    np.save(tmp_path / "plain.npy", arrays["q"])
    with pytest.raises(StudyError, match="plain.npy: not a support_ocp.npz"):
        read_start(tmp_path / "plain.npy", plants)
    (tmp_path / "broken.npz").write_bytes(b"PK\x03\x04 not a zip")
    with pytest.raises(StudyError, match="broken.npz: not a support_ocp.npz"):
        read_start(tmp_path / "broken.npz", plants)


def test_the_knot_dynamics_are_the_synthesis_of_the_same_instant(plants):
    """At a moving state with the contact point at rest, the hinge accelerations given: the
    knot's equations of the optimisation (KnotDynamics, PointMotion) solved for the base
    acceleration, the torques and the force, against the eq. (8) synthesis of the 16-DoF model
    on the rigid floor (arch held, the point held by a physical constraint) at that instant.
    Independent codes (RNEA residual rows vs the rank-revealing projection of METHOD eq. 4)."""
    from pydrake.autodiffutils import ExtractGradient, InitializeAutoDiff

    from drakesynth.engine.constraints import CoordinateProgram
    from drakesynth.engine.hermite_programs import HermiteProgram
    from drakesynth.model.plant import HINGES
    from drakesynth.optimize.flight_transcription import InverseDynamics, KnotDynamics
    from drakesynth.optimize.support_constraints import InKilonewtons, PointMotion, contact_pair
    from drakesynth.phases.rigid_support import RigidSupportConfig, start_sample

    plant, n = plants.plant, plants.nq
    rng = np.random.default_rng(7)
    x = on_the_balls_of_the_feet(plants)
    q = x[:n].copy()
    act = plants.actuated_v
    base = np.setdiff1d(np.arange(n), act)
    pair = contact_pair(plant, "metatarsal_medial", (0.0, 0.0))
    motion = PointMotion(plant, pair)
    v = np.zeros(n)
    v[act] = rng.normal(0.0, 2.0, len(act))
    v[base[2]] = 0.8  # a pitch rate; base x, z rates so that the point is at rest
    Jv = ExtractGradient(motion(InitializeAutoDiff(np.r_[q, v, np.zeros(n)])[:, 0]))[:2, n : 2 * n]
    v[base[:2]] = np.linalg.solve(
        Jv[:, base[:2]], -Jv[:, np.r_[base[2], act]] @ v[np.r_[base[2], act]]
    )
    a_hinge = rng.normal(0.0, 30.0, len(act))
    knot = InKilonewtons(KnotDynamics(InverseDynamics(plant, pair), 1.0, True), 2)
    nu = len(act)

    def rows(w):  # unknowns w = [base acceleration (3), u (nu), f (2, kN)]
        a = np.zeros(n)
        a[act], a[base] = a_hinge, w[:3]
        return np.r_[knot(np.r_[q, v, a, w[3 : 3 + nu], w[3 + nu :]]), motion(np.r_[q, v, a])[2:]]

    w = np.zeros(3 + nu + 2)
    A = np.array([(rows(w + e) - rows(w - e)) / 2.0 for e in np.eye(len(w))]).T  # linear in w
    w = np.linalg.solve(A, -rows(w))
    assert np.abs(rows(w)).max() < 1e-8
    u_ocp, f_ocp = w[3 : 3 + nu], w[3 + nu :] * 1e3
    # the solved knot obeys the momentum theorems: m a_cm = f + m g, dH_y/dt = ((p_WP - p_cm) x f)_y
    from drakesynth.optimize.flight_invariants import centroidal

    a_all = np.zeros(n)
    a_all[act], a_all[base] = a_hinge, w[:3]
    ctx, dt = plant.CreateDefaultContext(), 1e-6
    c_plus = centroidal(plant, ctx, q + v * dt, v + a_all * dt)
    c_minus = centroidal(plant, ctx, q - v * dt, v - a_all * dt)
    rate = (c_plus - c_minus) / (2 * dt)
    c = centroidal(plant, ctx, q, v)
    m = plant.CalcTotalMass(ctx)
    assert m * rate[2:4] == pytest.approx(f_ocp + m * np.array([0.0, -G]), abs=1e-3)
    r = -c[0:2]  # the point is at the origin
    assert rate[4] == pytest.approx(r[1] * f_ocp[0] - r[0] * f_ocp[1], abs=1e-3)
    q_full, v_full = plants.to_full(q[None], v[None])
    programs = []
    for j, name in enumerate(plants.tau_names):
        i = plant.GetJointByName(name).position_start()
        p = HermiteProgram([0.0, 0.1], [q[i], q[i] + 0.1 * v[i]], [v[i], v[i]], [a_hinge[j], 0.0])
        programs.append(CoordinateProgram(name, p))
    start = start_sample(np.r_[q_full[0], v_full[0]], programs,
                         RigidSupportConfig(points={"metatarsal_medial": "xz"}))  # fmt: skip
    tau = start["tau"][[HINGES.index(nm) for nm in plants.tau_names]]
    assert np.abs(f_ocp).max() > 100.0 and np.abs(u_ocp).max() > 20.0  # a real load
    assert start["metatarsal_medial"][[0, 2]] == pytest.approx(f_ocp, abs=1e-6)
    assert tau == pytest.approx(u_ocp, abs=1e-6)  # measured 1e-9 N, 1e-10 N m


def test_the_best_stage_is_the_lowest_scale_on_the_finest_grid_whose_synthesis_agrees():
    """best_stage: the feasible start never, a synthesis that took off early never, the finer
    grid before the lower scale; without any synthesis, the lowest scale solved.
    reported_stage: confirmed only where the synthesis's torques agree too."""
    from drakesynth.optimize.support_study import Stage, agrees, best_stage, reported_stage

    def stage(scale, knots, contact=(0.30, 0.30), H=(118.9, 118.8), cost="peak", peak=None):
        agreement = None if contact is None else {
            "contact_time_s": contact, "H_takeoff": H,
            "peak_torque_ratio": [scale, scale if peak is None else peak]}  # fmt: skip
        return Stage(scale, "kSolutionFound", cost, knots, solution=object(), agreement=agreement)

    early = stage(2.0, 21, contact=(0.35, 0.07), H=(118.9, -15.0))  # measured: lift-off
    off_H = stage(2.1, 21, H=(118.9, 116.0))
    coarse, fine = stage(2.2, 21), stage(2.5, 41, peak=2.53)
    track = stage(1.0, 41, cost="track")
    assert not agrees(early) and not agrees(off_H) and agrees(coarse)
    assert best_stage([track, early, off_H, coarse, fine]) is fine
    assert best_stage([track, early, off_H, coarse]) is coarse
    assert best_stage([early]) is None  # synthesised, none agrees
    unchecked = [stage(3.0, 21, contact=None), stage(2.5, 21, contact=None)]
    assert best_stage(unchecked) is unchecked[1]
    failed = Stage(1.5, "kIterationLimit", "peak", 21)
    assert best_stage([failed]) is None
    # measured on 21 knots: take-off and momentum agree at 2 x, the synthesis peaks at 6.43 x
    between = stage(2.0, 41, peak=6.43)
    assert agrees(between) and not agrees(between, torques=True) and agrees(fine, torques=True)
    assert reported_stage([fine, between]) == (fine, True)
    assert reported_stage([between]) == (between, False)
    assert reported_stage([early]) == (early, False)  # solved, nothing agrees
    assert reported_stage([failed, track]) == (None, False)


def test_the_continuation_retries_a_failed_stage_and_resumes_on_the_fine_grid(monkeypatch):
    """optimise_support's order of solves, with the program replaced by one that solves down to
    2.5 x on 13 knots and 3 x on 41 and every synthesis agreeing: the coarse grid ends at its
    first stage that agrees, the fine grid starts from it and runs the ladder out, a failure
    retried after the geometric mean once (``refinements=1``)."""
    from types import SimpleNamespace

    from drakesynth.optimize import support_study
    from drakesynth.optimize.flight_goal import FlightInfeasible

    tried = []

    class Program:
        def __init__(self, plants, goal, config, guess, lam):
            self.config, self.p_WP = config, None

        def solve(self, progress=None):
            knots, scale = self.config.knots, self.config.torque_scale
            tried.append((knots, round(scale, 3)))
            if scale < {13: 2.5, 41: 3.0}[knots]:
                raise FlightInfeasible("kIterationLimit", [])
            return SimpleNamespace(
                status="kSolutionFound", iterations=5, wall_time=1.0, scale=scale
            )

    def confirm(plants, goal, ocp, stage, progress=None):
        stage.agreement = {"contact_time_s": [0.3, 0.3], "H_takeoff": [118.9, 118.9]}

    monkeypatch.setattr(support_study, "SupportOcp", Program)

    def checks(plants, sol, p_WP):
        return {"peak_torque_ratio": {"knee": sol.scale}}

    monkeypatch.setattr(support_study, "support_checks", checks)
    monkeypatch.setattr(support_study, "solution_guess", lambda sol: (None, None))
    monkeypatch.setattr(support_study, "check_stage", confirm)
    config = SupportOcpConfig(knots=13)
    stages = support_study.optimise_support(None, SupportGoal(), config, None, None,
                                            scales=(5.0, 3.0, 2.0), progress=lambda m: None,
                                            refinements=1, fine_knots=(41,))  # fmt: skip
    assert tried == [(13, 100.0), (13, 5.0), (41, 5.0), (41, 3.0), (41, 2.0), (41, 2.449)]
    best = support_study.best_stage(stages)
    assert (best.knots, best.scale) == (41, 3.0)
    assert [s.solution is None for s in stages] == [False, False, False, False, True, True]


@pytest.mark.slow
def test_the_study_refined_onto_a_finer_grid_writes_a_push_off_its_synthesis_confirms(tmp_path):
    """systems/optimize_support.py on 7 knots at 5 x, then 13: the feasible start, the coarse
    stage (its synthesis loses the floor: too coarse), the same scale on 13 knots, whose
    synthesis takes off when the optimisation does with the same momentum; the force never
    pulls, stays in the cone, and the touchdown and take-off the goal asks for are met."""
    import json

    from systems.optimize_support import main

    out = tmp_path / "support"
    args = ["--knots", "7", "--fine-knots", "13", "--continuation", "5", "--out", str(out)]
    assert main(args) == 0
    summary = json.loads((out / "support_ocp.json").read_text())
    stages = summary["stages"]
    assert [(s["cost"], s["knots"]) for s in stages] == [("track", 7), ("peak", 7), ("peak", 13)]
    assert summary["best_knots"] == 13 and summary["best_scale"] == 5.0
    assert summary["best_confirmed_by_synthesis"]
    stage = stages[2]
    assert stage["synthesis_agrees"] and stage["iterations"] >= 1
    checks = stage["checks"]
    assert checks["least_normal_force_n"] >= -1e-3
    assert checks["largest_friction_ratio"] <= 1.0 + 1e-6
    assert checks["v_cm_touchdown"] == pytest.approx([-3.81, -0.5], abs=1e-4)
    assert checks["H_touchdown"] == pytest.approx(49.4, abs=1e-3)
    assert checks["v_cm_takeoff"] == pytest.approx([-0.94, 3.94], abs=0.05)
    assert max(checks["peak_torque_ratio"].values()) <= 5.0 + 1e-4
    assert checks["linear_momentum_theorem_rel"] < 1e-4
    contact, H = stage["agreement"]["contact_time_s"], stage["agreement"]["H_takeoff"]
    assert contact[1] == pytest.approx(contact[0], abs=0.005)  # measured 1e-6 s
    assert H[1] == pytest.approx(H[0], abs=1.0)  # measured 0.03 kg m^2/s
    for name in ("support_ocp.npz", "support_ocp.png", "synthesis/motion.npz"):
        assert (out / name).exists()
