"""The push-off's goal: its touchdown and the take-off it must reach (the bounds that
drakesynth.optimize.support_ocp places on its first and last knots; that module's doc says
what each field asks for)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class SupportGoal:
    """Touchdown and take-off (module doc). ``takeoff_state``: the welded plant's state the
    flight starts from (nq + nv); None: free but for the momentum bounds, the take-off v_x
    range, the hinge rates and the vanishing force."""

    v_cm_touchdown: tuple = (-3.81, -0.5)  # m/s, (x, z)
    H_touchdown: float = 49.4  # kg m^2/s, backward +
    takeoff_state: np.ndarray | None = None
    touchdown_posture: np.ndarray | None = None  # welded q (nq,): the hinges fixed there
    v_cm_tol: float = 0.02  # m/s
    H_tol: float = 0.5  # kg m^2/s
    angle_tol: float = 0.05  # rad, hinges and base pitch
    rate_tol: float = 1.0  # rad/s, hinges
    match_posture: bool = False  # also the take-off state's hinge angles, rates, base pitch
    takeoff_rate_limit: float | None = 10.0  # rad/s, every hinge at take-off (not with match)
    H_falls: bool = False  # H at take-off at most H at touchdown; H_never_rises: at every knot
    H_never_rises: bool = False
    H_rise_tol: float = 0.0  # kg m^2/s: with H_never_rises, the rise one interval may have
    takeoff_vx: tuple | None = None  # m/s (lo, hi): in place of the target's v_x (module doc)
    force_free_takeoff: bool = True
    hold_force_bw: float = 0.1  # f_z at least this [body weights] before the last interval
    contact_point: str = "metatarsal_medial"
    platform_height: float = 0.0  # m
    mu: float = 1.0  # friction; the study reads the platform model's (support_study.platform_mu)

    def __post_init__(self):
        if self.takeoff_vx is not None:
            lo, hi = self.takeoff_vx
            if not lo <= hi:
                raise ValueError(f"SupportGoal.takeoff_vx: (lo, hi) with lo <= hi, got {lo, hi}")
