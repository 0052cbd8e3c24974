"""The 14-element model: structure, anthropometry, whole-body numbers, dynamics, bad input."""

import numpy as np
import pytest
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant

from drakesynth.model.anthropometry import Subject, load_table, mass_fraction_sum, segments
from drakesynth.model.model_sdf import CONTACT_RADII, build_bodies, human_sdf, main
from drakesynth.model.parsing import ConfigureParser, models_dir, resolve_model
from drakesynth.model.plant import (
    BODIES,
    HINGES,
    REFERENCE_POSTURE,
    TUCK_POSTURE,
    base_velocity_indices,
    contact_point_positions,
    contact_point_velocities,
    lowest_contact_height,
    make_plant,
    set_posture,
)


@pytest.fixture(scope="module")
def human():
    return make_plant(platform=False)


def _whole_body(plant, context):
    com = plant.CalcCenterOfMassPositionInWorld(context)
    inertia = plant.CalcSpatialInertia(
        context, plant.world_frame(), [plant.GetBodyByName(b).index() for b in BODIES]
    ).Shift(com)
    return com, inertia.CalcRotationalInertia().CopyToFullMatrix3()[1, 1]


def test_structure(human):
    plant = human.plant
    assert plant.num_positions() == plant.num_velocities() == 16
    assert plant.num_actuators() == 13
    actuated = {plant.get_joint_actuator(a).joint().name() for a in plant.GetJointActuatorIndices()}
    assert actuated == set(HINGES)
    assert "base" not in actuated
    assert list(base_velocity_indices(plant, human.human)) == [0, 1, 2]
    for k, name in enumerate(BODIES, start=1):
        frame = plant.GetFrameByName(f"element_{k:02d}")
        assert frame.body().name() == name


def test_masses_follow_de_leva():
    plant = MultibodyPlant(0.0)
    ConfigureParser(Parser(plant)).AddModels(url="package://drakesynth/human.sdf")
    plant.Finalize()
    context = plant.CreateDefaultContext()
    assert plant.CalcTotalMass(context) == pytest.approx(65.0, rel=1e-9)
    rows = {(r["segment"], r["sex"]): r["mass_pct"] for r in load_table()}
    doubled = {"thigh": 2, "shank": 2, "upper_arm": 2, "forearm": 2, "hand": 2}
    expect = {
        "thigh": "thigh",
        "shank": "shank",
        "pelvis": "lower_trunk",
        "abdomen": "mid_trunk",
        "thorax": "upper_trunk",
        "head": "head_neck",
        "upper_arm": "upper_arm",
        "forearm": "forearm",
        "hand": "hand",
    }
    for body, table_name in expect.items():
        fraction = doubled.get(body, 1) * rows[(table_name, "M")] / 100.0
        assert plant.GetBodyByName(body).default_mass() == pytest.approx(fraction * 65.0, rel=1e-9)
    foot = sum(plant.GetBodyByName(b).default_mass() for b in BODIES[:5])
    assert foot == pytest.approx(2 * rows[("foot", "M")] / 100.0 * 65.0, rel=1e-9)


def test_female_table_is_renormalised_to_the_exact_mass():
    subject = Subject(1.65, 58.0, "F")
    total = sum(s.mass for s in segments(subject).values())
    assert total == pytest.approx(58.0, rel=1e-12)
    assert mass_fraction_sum("F") == pytest.approx(99.99, abs=1e-9)


def test_foot_composite_matches_de_leva():
    subject = Subject()
    foot = segments(subject)["foot"]
    parts = build_bodies(subject)[:5]
    mass = sum(b.mass for b in parts)
    # the heel pad's centre is one pad radius from the back of the heel
    x_heel = min(b.p_joint[0] for b in parts) - CONTACT_RADII["heel"]
    x_com = sum(b.mass * b.p_com[0] for b in parts) / mass
    assert mass == pytest.approx(foot.mass, rel=1e-12)
    assert x_com - x_heel == pytest.approx(foot.com_fraction * foot.length, abs=1e-9)
    z_com = sum(b.mass * b.p_com[1] for b in parts) / mass
    inertia = sum(
        b.inertia[1] + b.mass * ((b.p_com[0] - x_com) ** 2 + (b.p_com[1] - z_com) ** 2)
        for b in parts
    )
    assert inertia == pytest.approx(foot.inertia(foot.r_trans), rel=1e-9)


def test_standing_and_tucked_whole_body_numbers(human):
    plant = human.plant
    context = plant.CreateDefaultContext()
    set_posture(plant, context, REFERENCE_POSTURE)
    set_posture(plant, context, {}, base=(0.0, -lowest_contact_height(plant, context), 0.0))
    com, i_standing = _whole_body(plant, context)
    assert 0.53 <= com[2] / 1.70 <= 0.58
    # Santschi et al. (1963): 9.25 kg m^2 standing for 66.8 kg, 1.71 m; I scales with m h^2.
    santschi = 9.25 * (65.0 / 66.8) * (1.70 / 1.71) ** 2
    assert abs(i_standing / santschi - 1.0) <= 0.25
    set_posture(plant, context, TUCK_POSTURE)
    _, i_tuck = _whole_body(plant, context)
    assert 3.0 <= i_tuck <= 5.0


def test_contact_point_velocities_are_the_rates_of_their_positions(human):
    """v_WC against central differences of p_WC along q(t) = q0 + t v (every joint of this
    planar model has qdot = v): a sign or lever-arm error in the rigid-body transfer shows."""
    plant, instance = human.plant, human.human
    context = plant.CreateDefaultContext()
    set_posture(plant, context, {"knee": 0.4, "hip": -0.6, "ankle": 0.2}, base=(0.1, 1.0, -0.3))
    q0 = plant.GetPositions(context).copy()
    v = np.linspace(-3.0, 4.0, plant.num_velocities())
    plant.SetVelocities(context, v)
    rates = contact_point_velocities(plant, context, instance)
    h = 1e-6
    plant.SetPositions(context, q0 + h * v)
    ahead = contact_point_positions(plant, context, instance)
    plant.SetPositions(context, q0 - h * v)
    behind = contact_point_positions(plant, context, instance)
    for name, v_WC in rates.items():
        expected = (ahead[name] - behind[name])[[0, 2]] / (2 * h)
        np.testing.assert_allclose(v_WC, expected, atol=1e-6, err_msg=name)
        assert np.linalg.norm(expected) > 1.0  # the state moves every point


def test_equations_of_motion_match_the_plant():
    setup = make_plant(platform=False)
    plant = setup.plant
    diagram = setup.builder.Build()
    context = plant.GetMyMutableContextFromRoot(diagram.CreateDefaultContext())
    rng = np.random.default_rng(7)
    for _ in range(5):
        q = rng.uniform(-0.4, 0.4, 16)
        v = rng.uniform(-2.0, 2.0, 16)
        tau = rng.uniform(-20.0, 20.0, 13)
        plant.SetPositions(context, q)
        plant.SetVelocities(context, v)
        plant.get_actuation_input_port().FixValue(context, tau)
        M = plant.CalcMassMatrix(context)
        Cv = plant.CalcBiasTerm(context)
        tau_g = plant.CalcGravityGeneralizedForces(context)
        B = plant.MakeActuationMatrix()
        vdot = np.linalg.solve(M, tau_g - Cv + B @ tau)
        derivatives = plant.AllocateTimeDerivatives()
        plant.CalcTimeDerivatives(context, derivatives)
        xdot = derivatives.get_vector().CopyToVector()
        np.testing.assert_allclose(xdot[:16], v, atol=1e-12)
        np.testing.assert_allclose(xdot[16:], vdot, rtol=1e-9, atol=1e-8)


def test_generator_reproduces_the_checked_in_model():
    assert resolve_model("human.sdf").read_text() == human_sdf(Subject(1.70, 65.0, "M"))


def test_generator_command_writes_a_loadable_model(tmp_path):
    out = tmp_path / "tall.sdf"
    main(["--stature", "1.85", "--mass", "80", "--sex", "F", "--out", str(out)])
    setup = make_plant(platform=False, file_name=out)
    context = setup.plant.CreateDefaultContext()
    assert setup.plant.CalcTotalMass(context) == pytest.approx(80.0, rel=1e-9)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(mass=0.0), r"outside \[20, 250\] kg"),
        (dict(mass=-3.0), r"outside \[20, 250\] kg"),
        (dict(mass=1e6), r"outside \[20, 250\] kg"),
        (dict(mass=240.0, stature=1.5), "body-mass index 106.7"),
        (dict(mass=float("nan")), "finite"),
        (dict(stature=0.4), r"outside \[1.0, 2.5\] m"),
        (dict(stature=3.0), r"outside \[1.0, 2.5\] m"),
        (dict(sex="X"), "sex must be 'M' or 'F'"),
    ],
)
def test_bad_subject(kwargs, message):
    with pytest.raises(ValueError, match=message):
        Subject(**kwargs)


def test_missing_and_malformed_models(tmp_path):
    with pytest.raises(FileNotFoundError, match="'nobody.sdf' is not in drakesynth's models"):
        resolve_model("nobody.sdf")
    with pytest.raises(FileNotFoundError, match="absent.sdf does not exist"):
        make_plant(platform=False, file_name=tmp_path / "absent.sdf")
    broken = tmp_path / "broken.sdf"
    broken.write_text("<sdf version='1.9'><model name='x'><link name='a'></model>")
    with pytest.raises(ValueError, match="malformed model file .*broken.sdf"):
        make_plant(platform=False, file_name=broken)
    other = tmp_path / "box.sdf"
    other.write_text("<sdf version='1.9'><model name='x'><link name='a'/></model></sdf>")
    with pytest.raises(ValueError, match="not a drakesynth human"):
        make_plant(platform=False, file_name=other)
    assert (models_dir() / "package.xml").is_file()


def test_unknown_joint_names_are_reported(human):
    context = human.plant.CreateDefaultContext()
    with pytest.raises(ValueError, match="unknown joint 'elbw'"):
        set_posture(human.plant, context, {"elbw": 0.1})
