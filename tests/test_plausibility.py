"""The plausibility report (drakesynth.outputs.plausibility) on torques and powers fixed by hand."""

import numpy as np
import pytest

from drakesynth.model.plant import HINGES, MUSCLE_JOINTS
from drakesynth.model.torque_limits import torque_bounds
from drakesynth.outputs.plausibility import plausibility_report, report_lines


def samples(n=5):
    return np.zeros((n, len(HINGES))), np.zeros((n, len(HINGES)))


def test_every_muscular_hinge_is_reported_and_the_arch_is_not():
    tau, power = samples()
    report = plausibility_report(tau, power, HINGES, mass=65.0)
    assert list(report["torques"]) == list(MUSCLE_JOINTS)
    assert report["flags"] == [] and not report["power"]["exceeded"]


def test_torque_ratio_uses_the_direction_and_flags_an_excess():
    tau, power = samples()
    lower, upper = torque_bounds(["knee", "hip"])
    k, h = HINGES.index("knee"), HINGES.index("hip")
    tau[1, k] = 0.5 * lower[0]  # knee extension at half its maximum (572 N m)
    tau[2, k] = 1.2 * upper[0]  # knee flexion 1.2x its maximum (198 N m)
    tau[3, h] = -0.9 * lower[1]  # 0.9 of hip flexion's maximum... as a positive torque:
    report = plausibility_report(tau, power, HINGES, mass=65.0)
    knee, hip = report["torques"]["knee"], report["torques"]["hip"]
    assert knee["peak_ratio"] == pytest.approx(1.2) and knee["exceeded"]
    assert not knee["beyond_allowance"]
    assert knee["peak_negative_Nm"] == pytest.approx(-286.0)
    # +282.6 N m of hip extension against its 352 N m maximum
    assert hip["peak_ratio"] == pytest.approx(0.9 * 314 / 352) and not hip["exceeded"]
    assert report["flags"] == ["knee torque 1.20x its published maximum"]


def test_total_positive_power_against_the_whole_body_figure_and_evenness():
    tau, power = samples(3)
    k, s = HINGES.index("knee"), HINGES.index("shoulder")
    power[0, k], power[0, s] = 3000.0, 1500.0  # 4.5 kW at once > 60 W/kg x 65 kg = 3.9 kW
    power[1, k] = -3000.0  # negative power does not add to the positive peak
    report = plausibility_report(tau, power, HINGES, mass=65.0)
    p = report["power"]
    assert p["peak_total_positive_W"] == pytest.approx(4500.0)
    assert p["mean_total_positive_W"] == pytest.approx(4500.0 / 3)
    assert p["published_whole_body_peak_W"] == pytest.approx(3900.0) and p["exceeded"]
    assert p["mean_shares"]["knee"] == pytest.approx(6000 / 7500) and p["uneven"]
    assert any("joint power" in line for line in report_lines(report))


def test_total_positive_power_by_phase():
    tau, power = samples(4)
    k, s, a = HINGES.index("knee"), HINGES.index("shoulder"), HINGES.index("tarsometatarsal")
    power[0, k], power[1, s], power[2, k], power[3, k] = 2000.0, 500.0, 800.0, -900.0
    power[:, a] = 1e5  # an arch hinge: not a muscle, not counted
    support = np.array([True, True, False, False])
    report = plausibility_report(tau, power, HINGES, mass=65.0,
                                 phases={"support": support, "flight": ~support})  # fmt: skip
    by = report["power"]["by_phase"]
    assert by["support"] == {"peak_total_positive_W": 2000.0, "mean_total_positive_W": 1250.0}
    assert by["flight"] == {"peak_total_positive_W": 800.0, "mean_total_positive_W": 400.0}
    assert "by phase: support peak 2000 W (mean 1250), flight peak 800 W" in "\n".join(
        report_lines(report)
    )
    # a mask picks the report's samples; the phases stay masks over all samples
    masked = plausibility_report(tau, power, HINGES, 65.0, mask=~support,
                                 phases={"support": support})  # fmt: skip
    assert masked["power"]["by_phase"]["support"]["peak_total_positive_W"] == 2000.0
    assert masked["power"]["peak_total_positive_W"] == 800.0


def test_a_hinge_past_both_ends_of_its_range_names_both():
    """The default run's ankle: dorsiflexed to -0.52 rad in the crouch and plantarflexed to
    1.24 at take-off, against [-0.35, 0.87]: 0.17 below and 0.37 above, both printed."""
    from drakesynth.model.joint_ranges import ANATOMICAL_RANGES
    from drakesynth.outputs.plausibility import angle_report

    lo, hi = ANATOMICAL_RANGES["ankle"]
    q = np.array([[lo - 0.17], [0.0], [hi + 0.37]])
    (ankle,) = angle_report(q, ["ankle"]).values()
    assert (ankle["below_rad"], ankle["above_rad"], ankle["beyond_rad"]) == pytest.approx(
        (0.17, 0.37, 0.37))  # fmt: skip
    tau, power = samples(3)
    report = plausibility_report(tau, power, HINGES, mass=65.0, q=q, q_names=["ankle"])
    line = next(x for x in report_lines(report) if x.strip().startswith("ankle angle"))
    assert "EXCEEDS by 0.37 rad (0.17 below, 0.37 above)" in line


def test_angles_against_the_anatomical_ranges():
    from drakesynth.model.joint_ranges import ANATOMICAL_RANGES

    tau, power = samples(4)
    names = ["base_x", "knee", "hip", "elbow"]
    q = np.zeros((4, 4))
    q[:, 0] = 10.0  # the base is no hinge: never checked
    q[1, 1] = 4.1  # the knee folded 1.5 rad past its 2.6 rad flexion
    q[2, 2] = ANATOMICAL_RANGES["hip"][0] - 0.005  # 5 mrad past: within ANGLE_TOLERANCE
    q[3, 3] = -0.3  # elbow hyperextended 0.2 rad past its -0.1
    report = plausibility_report(tau, power, HINGES, mass=65.0, q=q, q_names=names)
    angles = report["angles"]
    assert list(angles) == ["knee", "hip", "elbow"]
    assert angles["knee"]["max_rad"] == 4.1 and angles["knee"]["exceeded"]
    assert angles["knee"]["beyond_rad"] == pytest.approx(4.1 - ANATOMICAL_RANGES["knee"][1])
    assert not angles["hip"]["exceeded"] and angles["hip"]["beyond_rad"] == pytest.approx(0.005)
    assert angles["elbow"]["beyond_rad"] == pytest.approx(0.2)
    assert [f.split()[0] for f in report["flags"]] == ["knee", "elbow"]
    lines = report_lines(report)
    knee = [line for line in lines if line.strip().startswith("knee angle")]
    assert len(knee) == 1 and "EXCEEDS by 1.50 rad (1.50 above)" in knee[0]
    elbow = next(line for line in lines if line.strip().startswith("elbow angle"))
    assert "EXCEEDS by 0.20 rad (0.20 below)" in elbow
