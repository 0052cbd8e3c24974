"""drakesynth.outputs.tumbling_ranges: the somersault against typical tumbling values."""

import pytest

from drakesynth.outputs.tumbling_ranges import TUMBLING_RANGES, tumbling_lines, tumbling_report


def gymnast():
    """A take-off inside every range, the momentum falling in contact."""
    return dict(touchdown_v=(-5.0, -1.0), takeoff_v=(-1.0, 4.5), H_touchdown=130.0,
                H_takeoff=110.0, flight_time=0.9, peak_reaction_bw=10.0)  # fmt: skip


def test_a_gymnasts_values_raise_no_flag():
    report = tumbling_report(**gymnast())
    assert report["flags"] == []
    assert all(c["within"] for c in report["checks"].values())
    assert tumbling_lines(report) == ["tumbling ranges: 6 of 6 within"]


@pytest.mark.parametrize(
    "change, flag",
    [
        (dict(touchdown_v=(-3.81, -0.5)), "touchdown_v_x_m_s -3.81 outside the typical [-7, -4.5]"),
        (dict(touchdown_v=(5.0, -1.0)), "touchdown_v_x_m_s 5.00 outside"),  # forward: a sign
        (dict(touchdown_v=(-5.0, 1.0)), "touchdown_v_z_m_s 1.00 outside the typical [-1.5, -0.5]"),
        (dict(takeoff_v=(-1.0, 3.9)), "takeoff_v_z_m_s 3.90 outside the typical [4, 5]"),
        (dict(flight_time=0.6), "flight_time_s 0.60 outside"),
        (dict(peak_reaction_bw=15.0), "peak_reaction_bw 15.00 outside the typical [8, 14]"),
        (dict(H_takeoff=131.0), "central momentum rises in contact, 130.0 -> 131.0"),
    ],
)
def test_each_value_outside_its_range_is_flagged_alone(change, flag):
    report = tumbling_report(**{**gymnast(), **change})
    assert len(report["flags"]) == 1 and report["flags"][0].startswith(flag)
    assert tumbling_lines(report)[0] == "tumbling ranges: 5 of 6 within"


def test_the_range_ends_are_inside():
    lo = {k: v[0] for k, v in TUMBLING_RANGES.items()}
    report = tumbling_report((lo["touchdown_v_x_m_s"], lo["touchdown_v_z_m_s"]),
                             (0.0, lo["takeoff_v_z_m_s"]), 1.0, 0.999, lo["flight_time_s"],
                             lo["peak_reaction_bw"])  # fmt: skip
    assert report["flags"] == []
    assert tumbling_report((-5.0, -0.4999999), (0.0, 4.5), 2.0, 1.0, 0.9, 10.0)["flags"] == []
    assert tumbling_report((-5.0, -0.49), (0.0, 4.5), 2.0, 1.0, 0.9, 10.0)["flags"] != []
