"""The hands' grip as a prescribed internal force (drakesynth.phases.grip_force)."""

import numpy as np
import pytest
from pydrake.multibody.tree import JacobianWrtVariable

from drakesynth.model.plant import HINGES, make_plant, set_posture
from drakesynth.outputs.record import kinematic_series
from drakesynth.phases.flight import FlightConfig, simulate_flight
from drakesynth.phases.grip_force import GripForce, GripProfile, grip_jacobian

G = 9.81


def test_profile_holds_linearly_between_its_knots_and_is_zero_outside():
    p = GripProfile([0.1, 0.2, 0.4], [[100.0, -50.0], [300.0, 50.0], [0.0, 0.0]])
    np.testing.assert_allclose(p.force(0.15), [200.0, 0.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(p.force(0.3), [150.0, 0.0, 25.0], atol=1e-9)
    assert not p.force(0.05).any() and not p.force(0.41).any()


@pytest.mark.parametrize(
    "t, f, message",
    [([0.1], [[1.0, 0.0]], ">= 2 increasing"), ([0.2, 0.1], [[1, 0], [1, 0]], "increasing"),
     ([0.1, 0.2], [[np.nan, 0], [1, 0]], "NaN")],
)  # fmt: skip
def test_profile_rejects_bad_input(t, f, message):
    with pytest.raises(ValueError, match=message):
        GripProfile(t, f)


def posture():
    setup = make_plant(platform=False)
    plant, ctx = setup.plant, setup.plant.CreateDefaultContext()
    set_posture(plant, ctx, {"knee": 1.8, "hip": -1.9, "shoulder": 1.0, "elbow": 0.8},
                base=(0.3, 1.0, 0.7))  # fmt: skip
    return setup, plant, ctx


def test_the_pair_has_no_net_force_and_the_virtual_power_of_two_point_forces():
    setup, plant, ctx = posture()
    rng = np.random.default_rng(3)
    v = rng.normal(size=plant.num_velocities())
    plant.SetVelocities(ctx, v)
    profile = GripProfile([0.0, 1.0], [[250.0, -120.0], [250.0, -120.0]])
    grip = GripForce(plant, setup.human, profile, t0=2.0)
    gctx = grip.CreateDefaultContext()
    gctx.SetTime(2.5)
    grip.state_port.FixValue(gctx, plant.GetPositionsAndVelocities(ctx))
    tau = grip.force_port.Eval(gctx)
    f = np.array([250.0, 0.0, -120.0])
    np.testing.assert_allclose(grip.hand_port.Eval(gctx), f)
    # the base's translations see f - f = 0
    base = plant.GetJointByName("base")
    i = base.velocity_start()
    np.testing.assert_allclose(tau[i : i + 2], 0.0, atol=1e-10)
    # tau . v = f . (v_WA - v_WB): the velocities of the two points by finite differences
    world = plant.world_frame()
    a = plant.GetBodyByName("hand").body_frame()
    b = plant.GetBodyByName("shank").body_frame()

    p_AQ = np.array([0.0, 0.0, -0.09])
    # B: the shank's material point under the hand in this posture (not the grip point p_BQ)
    p_BA = b.CalcPoseInWorld(ctx).inverse() @ (a.CalcPoseInWorld(ctx) @ p_AQ)
    p_WB_grip = b.CalcPoseInWorld(ctx) @ np.array([0.0, 0.0, 0.25])
    assert np.linalg.norm(a.CalcPoseInWorld(ctx) @ p_AQ - p_WB_grip) > 0.05  # off the grip

    def gap(q):
        plant.SetPositions(ctx, q)
        pa = plant.CalcPointsPositions(ctx, a, p_AQ, world).ravel()
        pb = plant.CalcPointsPositions(ctx, b, p_BA, world).ravel()
        return pa - pb

    q = plant.GetPositions(ctx)
    qdot = plant.MapVelocityToQDot(ctx, v)
    h = 1e-6
    v_gap = (gap(q + h * qdot) - gap(q - h * qdot)) / (2 * h)
    assert tau @ v == pytest.approx(f @ v_gap, rel=1e-6)
    plant.SetPositions(ctx, q)
    J = grip_jacobian(plant, ctx, a, b, profile)
    np.testing.assert_allclose(J.T @ f, tau, atol=1e-9)
    assert (
        plant.CalcJacobianTranslationalVelocity(
            ctx, JacobianWrtVariable.kV, a, np.zeros(3), world, world
        ).shape
        == J.shape
    )


def test_a_flight_with_the_grip_keeps_the_com_parabola_and_its_momentum():
    """Momentum theorems on the dynamics themselves (no projection): the pair acts at one
    world point, so the CoM falls at g and the central momentum stays constant, although the
    hands of this hand-set tuck are nowhere near the grip point; the pair does change the
    hinge torques (its teeth)."""
    from drakesynth.optimize.flight_study import rigid_takeoff

    x0 = rigid_takeoff(v_z=5.0, H=80.0)
    f = np.array([[0.0, 0.0], [400.0, -300.0], [400.0, -300.0], [0.0, 0.0]])
    profile = GripProfile([0.05, 0.1, 0.25, 0.3], f)
    runs = [simulate_flight(x0, 0.0, 0.35, FlightConfig(rotations=1.0, grip=grip,
                                                        sample_period=0.002), record=True)
            for grip in (profile, None)]  # fmt: skip
    run = runs[0]
    setup = make_plant(platform=False)
    plant, ctx = setup.plant, setup.plant.CreateDefaultContext()
    world = plant.world_frame()
    a = plant.GetBodyByName("hand").body_frame()
    b = plant.GetBodyByName("shank").body_frame()
    series = kinematic_series(plant, ctx, run.samples_x)
    gaps = []
    for k, x in enumerate(run.samples_x):
        plant.SetPositionsAndVelocities(ctx, x)
        J = plant.CalcJacobianCenterOfMassTranslationalVelocity(
            ctx, JacobianWrtVariable.kV, world, world
        )
        bias = plant.CalcBiasCenterOfMassTranslationalAcceleration(
            ctx, JacobianWrtVariable.kV, world, world
        )
        np.testing.assert_allclose(J @ run.samples_vdot[k] + bias, [0, 0, -G], atol=1e-7 * G)
        p_WA = plant.CalcPointsPositions(ctx, a, np.array([0, 0, -0.09]), world)
        p_WB = plant.CalcPointsPositions(ctx, b, np.array([0, 0, 0.25]), world)
        gaps.append(np.linalg.norm(p_WA - p_WB))
    t, H = run.samples_t, series["H_back"]
    inside = (t >= 0.1) & (t <= 0.25)
    assert min(np.array(gaps)[inside]) > 0.05  # the hands are off the grip point
    # the pair at two points would turn the body by int (p_WA - p_WB) x f dt, several units
    assert np.ptp(H) < 1e-4 * abs(H[0])
    k = HINGES.index("thoracic")
    tau_grip, tau_free = (np.interp(0.2, r.samples_t, r.samples_tau[:, k]) for r in runs)
    assert abs(tau_grip - tau_free) > 20.0
