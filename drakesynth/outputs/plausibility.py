"""Is the motion human? Every muscular hinge's torque and power against published figures.

- Torques: the peak of tau / maximum over the samples, per hinge and in the torque's own
  direction, with the two-sided maxima of :mod:`drakesynth.model.torque_limits` (each cited
  there). A ratio above 1 is flagged; ``allowance`` (default 1.5) is the eccentric allowance
  beyond which a value is beyond any human.
- Power: the peak of the summed positive joint power against a whole-body peak of 60 W/kg
  in a maximal countermovement jump (Sayers et al. 1999, Med Sci Sports Exerc 31:572), and
  how the mean power spreads over the joints (the paper's principle of evenly distributed
  power: a joint carrying more than ``max_share`` of the mean power is flagged).

- Angles (when given): each hinge's least and largest angle against its anatomical range of
  motion (drakesynth.model.joint_ranges: typical adult ranges, assumed), flagged beyond it.

The passive foot-arch hinges carry no muscle torque and are left out.
"""

from __future__ import annotations

import numpy as np

from drakesynth.model.joint_ranges import ANATOMICAL_RANGES
from drakesynth.model.plant import MUSCLE_JOINTS
from drakesynth.model.torque_limits import JOINT_MAXIMA, torque_ratio

#: Whole-body peak power in a maximal jump [W/kg] (Sayers et al. 1999).
PEAK_POWER_W_PER_KG = 60.0
#: [rad] an angle counts as beyond its range past this (0.6 deg): the textbook ranges are whole
#: degrees, and an optimised flight bounded at its knots passes a limit between them by a few
#: milliradians (measured on the showcase: hip 0.003, lumbar 0.004, elbow 0.004 rad)
ANGLE_TOLERANCE = 0.01
SAYERS = "Sayers et al. 1999, Med Sci Sports Exerc 31:572 (60 W/kg peak in a maximal jump)"


def total_positive_power(power) -> np.ndarray:
    """The total positive joint power sum_j max(0, P_j) [W] of each sample of ``power``
    (N x joints)."""
    return np.clip(np.asarray(power, float), 0.0, None).sum(axis=1)


ECCENTRIC_ALLOWANCE = 1.5  # x the two-sided published maxima: beyond any human


def plausibility_report(
    tau: np.ndarray,
    power: np.ndarray,
    tau_names,
    mass: float,
    mask=None,
    allowance: float = ECCENTRIC_ALLOWANCE,
    max_share: float = 0.4,
    q=None,
    q_names=None,
    phases=None,
) -> dict:
    """The report over the samples ``mask`` (all when None) of tau, power (N x len(names))
    and, when given, the coordinates ``q`` (N x len(q_names)). ``phases`` (name -> sample
    mask over all samples) adds each phase's peak and mean total positive power
    (``power["by_phase"]``)."""
    tau, power = np.asarray(tau, float), np.asarray(power, float)
    names = [n for n in tau_names if n in MUSCLE_JOINTS]
    cols = [list(tau_names).index(n) for n in names]
    every = total_positive_power(power[:, cols])  # all samples: the phases' masks
    by_phase = {
        name: {"peak_total_positive_W": float(every[m].max(initial=0.0)),
               "mean_total_positive_W": float(every[m].mean()) if m.any() else 0.0}
        for name, m in ((n, np.asarray(m, bool)) for n, m in (phases or {}).items())
    }  # fmt: skip
    if mask is not None:
        tau, power = tau[mask], power[mask]
    angles = None if q is None else angle_report(q if mask is None else np.asarray(q)[mask],
                                                 q_names)  # fmt: skip
    ratio = torque_ratio(tau[:, cols], names)
    torques = {}
    for k, name in enumerate(names):
        m = JOINT_MAXIMA[name]
        lower, upper = m.bounds
        peak_ratio = float(ratio[:, k].max(initial=0.0))
        torques[name] = {
            "peak_positive_Nm": float(tau[:, cols[k]].max(initial=0.0)),
            "peak_negative_Nm": float(tau[:, cols[k]].min(initial=0.0)),
            "published_max_Nm": [float(lower), float(upper)],
            "peak_ratio": peak_ratio,
            "exceeded": peak_ratio > 1.0,
            "beyond_allowance": peak_ratio > allowance,
            "source": m.source,
        }
    positive = np.clip(power[:, cols], 0.0, None)
    total = every if mask is None else every[mask]
    mean = np.abs(power[:, cols]).mean(axis=0)
    shares = mean / mean.sum() if mean.sum() > 0 else np.zeros_like(mean)
    limit = PEAK_POWER_W_PER_KG * mass
    return {
        "torques": torques,
        "power": {
            "peak_total_positive_W": float(total.max(initial=0.0)),
            "mean_total_positive_W": float(total.mean()) if len(total) else 0.0,
            "published_whole_body_peak_W": limit,
            "exceeded": bool(total.max(initial=0.0) > limit),
            "source": SAYERS,
            "peak_W": {n: float(positive[:, k].max(initial=0.0)) for k, n in enumerate(names)},
            "mean_abs_W": {n: float(mean[k]) for k, n in enumerate(names)},
            "mean_shares": {n: float(shares[k]) for k, n in enumerate(names)},
            "largest_share": float(shares.max(initial=0.0)),
            "uneven": bool(shares.max(initial=0.0) > max_share),
            "by_phase": by_phase,
        },
        "flags": [
            f"{n} torque {t['peak_ratio']:.2f}x its published maximum"
            for n, t in torques.items()
            if t["exceeded"]
        ]
        + (
            [f"total positive joint power {total.max():.0f} W > {limit:.0f} W"]
            if total.max(initial=0.0) > limit
            else []
        )
        + (
            []
            if angles is None
            else [
                f"{n} angle {a['min_rad']:.2f} .. {a['max_rad']:.2f} rad beyond its range "
                f"[{a['range_rad'][0]:.2f}, {a['range_rad'][1]:.2f}] rad"
                for n, a in angles.items()
                if a["exceeded"]
            ]
        ),  # fmt: skip
        "angles": angles,
        "mass_kg": float(mass),
    }


def angle_report(q, q_names) -> dict:
    """Hinge -> least and largest angle [rad], its anatomical range, by how much it is passed
    below and above (0 within; ``beyond_rad`` the larger) and whether that exceeds
    ANGLE_TOLERANCE."""
    q = np.asarray(q, float)
    out = {}
    for name in MUSCLE_JOINTS:
        if name not in q_names:
            continue
        x = q[:, list(q_names).index(name)]
        lo, hi = ANATOMICAL_RANGES[name]
        below, above = max(lo - x.min(initial=lo), 0.0), max(x.max(initial=hi) - hi, 0.0)
        beyond = max(below, above)
        out[name] = dict(min_rad=float(x.min()), max_rad=float(x.max()),
                         range_rad=[lo, hi], beyond_rad=float(beyond),
                         below_rad=float(below), above_rad=float(above),
                         exceeded=bool(beyond > ANGLE_TOLERANCE))  # fmt: skip
    return out


def report_lines(report: dict) -> list[str]:
    """The report as printed lines, one per hinge plus the power."""
    lines = []
    for name, t in report["torques"].items():
        mark = "EXCEEDS" if t["exceeded"] else "within"
        lo, hi = t["published_max_Nm"]
        lines.append(
            f"{name:>9s} torque {t['peak_negative_Nm']:7.0f} .. {t['peak_positive_Nm']:6.0f} N m: "
            f"{t['peak_ratio']:.2f}x, {mark} the published [{lo:.0f}, {hi:.0f}] N m"
        )
    p = report["power"]
    mark = "EXCEEDS" if p["exceeded"] else "within"
    lines.append(
        f"total positive joint power peak {p['peak_total_positive_W']:.0f} W, {mark} the "
        f"published whole-body {p['published_whole_body_peak_W']:.0f} W; largest share of the "
        f"mean power {100 * p['largest_share']:.0f} %"
    )
    if p.get("by_phase"):
        lines.append("  by phase: " + ", ".join(
            f"{n} peak {v['peak_total_positive_W']:.0f} W (mean {v['mean_total_positive_W']:.0f})"
            for n, v in p["by_phase"].items()))  # fmt: skip
    for name, a in (report.get("angles") or {}).items():
        mark = "within"
        if a["exceeded"]:  # each side passed by more than the tolerance
            sides = [f"{a[k + '_rad']:.2f} {k}" for k in ("below", "above")
                     if a.get(k + "_rad", 0.0) > ANGLE_TOLERANCE]  # fmt: skip
            mark = f"EXCEEDS by {a['beyond_rad']:.2f} rad ({', '.join(sides)})"
        lo, hi = a["range_rad"]
        lines.append(f"{name:>9s} angle {a['min_rad']:6.2f} .. {a['max_rad']:5.2f} rad: {mark} "
                     f"the range [{lo:.2f}, {hi:.2f}]")  # fmt: skip
    return lines
