"""Is the somersault's touchdown, support and flight like a gymnast's? Typical ranges.

The ranges below are the typical values of tumbling take-offs into multiple backward
somersaults (round-off / flic-flac entry) as summarised for this project from the
biomechanics literature; the original measurements were not available in full text, so they
are checked as ranges, not as one cited subject:

- touchdown of the last contact: horizontal CoM velocity 4.5-7 m/s backward (about 4.5-6,
  at most about 7), vertical -1.5 to -0.5 m/s;
- the central angular momentum falls during contact (H_take-off < H_touchdown: the body
  arrives extended and rotating after the flic-flac; the paper's Fig. 7 shows the same);
- take-off vertical CoM velocity 4-5 m/s, flight 0.8-1.0 s;
- peak ground reaction 8-14 body weights.

Each value outside its range is flagged (``flags``), never silent.
"""

from __future__ import annotations

#: (low, high) of each checked quantity, in the summary's units and signs (backward is -x).
TUMBLING_RANGES = {
    "touchdown_v_x_m_s": (-7.0, -4.5),
    "touchdown_v_z_m_s": (-1.5, -0.5),
    "takeoff_v_z_m_s": (4.0, 5.0),
    "flight_time_s": (0.8, 1.0),
    "peak_reaction_bw": (8.0, 14.0),
}
#: relative slack at a range's ends: a value set to an end (the touchdown's -0.5 m/s) is
#: within it after the round-off of computing it back from the state
EDGE = 1e-6
SOURCE = ("typical tumbling take-offs into multiple backward somersaults (literature summary; "
          "the original measurements not available in full text)")  # fmt: skip


def tumbling_report(touchdown_v, takeoff_v, H_touchdown, H_takeoff, flight_time,
                    peak_reaction_bw) -> dict:  # fmt: skip
    """Each quantity against TUMBLING_RANGES and the fall of the central momentum in contact.

    ``touchdown_v``, ``takeoff_v``: CoM velocity (v_x, v_z) [m/s]; ``H_*`` the central angular
    momentum [kg m^2/s, backward +]; ``flight_time`` [s]."""
    values = {
        "touchdown_v_x_m_s": float(touchdown_v[0]),
        "touchdown_v_z_m_s": float(touchdown_v[1]),
        "takeoff_v_z_m_s": float(takeoff_v[1]),
        "flight_time_s": float(flight_time),
        "peak_reaction_bw": float(peak_reaction_bw),
    }
    checks = {}
    for name, value in values.items():
        lo, hi = TUMBLING_RANGES[name]
        within = lo - EDGE * abs(lo) <= value <= hi + EDGE * abs(hi)
        checks[name] = dict(value=value, range=[lo, hi], within=bool(within))
    falls = bool(H_takeoff < H_touchdown)
    checks["H_falls_in_contact"] = dict(value=[float(H_touchdown), float(H_takeoff)],
                                        within=falls)  # fmt: skip
    flags = [
        f"{name} {c['value']:.2f} outside the typical [{c['range'][0]:g}, {c['range'][1]:g}]"
        for name, c in checks.items()
        if not c["within"] and name != "H_falls_in_contact"
    ]
    if not falls:
        flags.append(f"central momentum rises in contact, {H_touchdown:.1f} -> {H_takeoff:.1f} "
                     "kg m^2/s (a gymnast's falls)")  # fmt: skip
    return dict(checks=checks, flags=flags, source=SOURCE)


def tumbling_lines(report: dict) -> list[str]:
    """The report as printed lines: one summary line, then each flag."""
    n = len(report["checks"])
    ok = sum(c["within"] for c in report["checks"].values())
    return [f"tumbling ranges: {ok} of {n} within"] + [f"  FLAG {f}" for f in report["flags"]]
