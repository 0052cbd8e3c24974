"""The push-off as a program-optimisation problem: parameters of its quartic-span programs ->
the support-phase synthesis -> take-off state and torque ratios (METHOD.md section 6).

Parameter names address the push-off configuration (drakesynth.phases.support.PushOffConfig):
``"contact_time"``, ``"crouch_fraction"``, ``"hold_time"`` (the knot times), or
``"crouch_posture.knee"``, ``"takeoff_posture.hip"``, ``"takeoff_rates.ankle"``,
``"crouch_rates.shoulder"``, ``"touchdown_rates.knee"`` (knot values and knot rates of one
hinge's span chain); ``"touchdown_posture.hip"`` sets the touchdown's hinge angle, which is
also the first knot of that hinge's chain; ``"crouch_fractions.knee"`` that hinge's own
crouch knot time (a fraction of the contact time; unset, the shared ``crouch_fraction``).

The goal quantities at take-off (the first sample without contact force):
- ``H_back``: central angular momentum, backward positive [kg m^2/s] (constant in flight);
- ``v_x``: horizontal CoM velocity [m/s] (constant in flight);
- ``pelvis_pitch``: the pelvis's backward pitch from upright [rad] (a take-off leaning back
  needs fewer turns in flight to land upright: the flight's rotations are counted from it);
- ``v_z_ref``: vertical CoM velocity referred to the height ``z_ref``,
  sign(v_z) sqrt(v_z^2 + 2 g (z_cm - z_ref)) [m/s]: the same apex (hence flight time to a
  landing at a given height) as the take-off's (v_z, z_cm), but constant along the flight
  parabola, so the take-off detection's 1 ms sampling does not make it jump by g dt.

:func:`takeoff_for_rotations` turns a number of rotations into the H_back the flight needs.

Cost of one forward synthesis (the showcase push-off, 0.19 s of contact; measured with
benchmarks/bench_support.py): 13 s wall at the default integration, 7.8 s at the reduced
problem's (accuracy 3e-2, 10 cm/s friction regularisation); the synthesis in Python is most
of it. A forward-difference gradient costs n + 1 of them, so the default problem keeps n = 8
and the reduced problem of the tests n = 2.
"""

from __future__ import annotations

import copy
import math
import time
from dataclasses import dataclass, field

import numpy as np

from drakesynth.model.plant import MUSCLE_JOINTS
from drakesynth.model.torque_limits import torque_bounds, torque_ratio
from drakesynth.optimize.program_problem import Goal, Outcome, Parameter, ProgramProblem, soft_peak
from drakesynth.outputs.plausibility import total_positive_power
from drakesynth.phases.flight_state import PELVIS_CHAIN

G = 9.81
DICT_FIELDS = (
    "touchdown_posture",
    "crouch_posture",
    "crouch_rates",
    "takeoff_posture",
    "takeoff_rates",
    "touchdown_rates",
    "crouch_fractions",
)
TIME_FIELDS = ("contact_time", "crouch_fraction", "hold_time")
#: The touchdown state's numbers, addressed as ``"touchdown.<name>"``: the CoM velocity
#: (v_x, v_z) [m/s], the central momentum H_back [kg m^2/s] and the foot's pitch [rad]
TOUCHDOWN_FIELDS = ("v_x", "v_z", "H_back", "foot_pitch")
#: The peak cost's term of the total positive joint power (push_off_problem's ``power_ref``)
POWER_TERM = "power"
#: The showcase's take-off (default PushOffConfig, continuous support phase; measured at the
#: take-off event): its flight lands four tucked rotations (drakesynth.studies.somersault).
SHOWCASE_TAKEOFF = dict(rotations=4.0, H_back=120.14, v_z=4.030, z_cm=1.114, v_x=-0.578)


def configure(base, values: dict):
    """A copy of the push-off configuration ``base`` with the named parameters set."""
    cfg = copy.deepcopy(base)
    for name, value in values.items():
        head, _, joint = name.partition(".")
        if head in TIME_FIELDS and not joint:
            setattr(cfg, head, float(value))
        elif head == "touchdown" and joint in TOUCHDOWN_FIELDS:
            if joint in ("v_x", "v_z"):
                v_x, v_z = cfg.v_cm
                cfg.v_cm = (float(value), v_z) if joint == "v_x" else (v_x, float(value))
            else:
                setattr(cfg, joint, float(value))
        elif head in DICT_FIELDS and joint in MUSCLE_JOINTS:
            getattr(cfg, head)[joint] = float(value)
        else:
            raise ValueError(
                f"unknown push-off parameter {name!r}; use one of {list(TIME_FIELDS)}, "
                f"'touchdown.<{'|'.join(TOUCHDOWN_FIELDS)}>' or "
                f"'<{'|'.join(DICT_FIELDS)}>.<hinge>' with a hinge of {list(MUSCLE_JOINTS)}"
            )
    return cfg


def touchdown_values(cfg) -> dict:
    """The touchdown of the push-off configuration ``cfg`` as ``configure`` names -> values."""
    v_x, v_z = cfg.v_cm
    values = dict(v_x=v_x, v_z=v_z, H_back=cfg.H_back, foot_pitch=cfg.foot_pitch)
    return {f"touchdown.{k}": float(values[k]) for k in TOUCHDOWN_FIELDS}


def program_values(cfg) -> dict:
    """The programs of the push-off configuration ``cfg`` as ``configure`` names -> values
    (the knot times, and every hinge's knot values and rates; a rate not given is 0; a hinge's
    own crouch time only where it is set)."""
    out = {name: float(getattr(cfg, name)) for name in TIME_FIELDS}
    for head in DICT_FIELDS:
        values = getattr(cfg, head)
        joints = [j for j in MUSCLE_JOINTS if j in values] if head == "crouch_fractions" else (
            MUSCLE_JOINTS)  # fmt: skip
        out.update({f"{head}.{j}": float(values.get(j, 0.0)) for j in joints})
    return out


def synthesise_push_off(cfg, max_wall: float | None = None):
    """THE forward model: the support-phase synthesis of the push-off ``cfg`` (one home: the
    only call into drakesynth.phases.support, re-wired here when its API changes).
    Returns (record restricted to the support samples, took_off, summary)."""
    from drakesynth.phases.support import run_push_off

    result = run_push_off(cfg, max_wall=max_wall)
    record = result.record.select(result.record.t <= result.takeoff_time + 1e-12)
    return record, bool(result.summary["took_off"]), result.summary


@dataclass
class PushOffForward:
    """Picklable forward model: parameter values -> Outcome of the push-off from ``base``."""

    base: object  # PushOffConfig
    z_ref: float = SHOWCASE_TAKEOFF["z_cm"]
    rho: float = 30.0  # soft-maximum sharpness (ratio units)
    max_wall: float | None = 300.0
    joints: tuple = field(default=tuple(MUSCLE_JOINTS))
    power_ref: float | None = None  # W: also the total positive power's ratio to it ("power")

    def __call__(self, values: dict) -> Outcome:
        start = time.perf_counter()
        record, took_off, summary = synthesise_push_off(configure(self.base, values), self.max_wall)
        if not took_off:
            return Outcome(ok=False, reason="no take-off within the time or wall budget")
        out = takeoff_outcome(record, self.joints, self.z_ref, self.rho, self.power_ref)
        out.result, out.wall_time = (record, summary), time.perf_counter() - start
        return out


def takeoff_outcome(record, joints, z_ref: float, rho: float, power_ref=None) -> Outcome:
    """Goal quantities at the record's last sample and the torque-ratio terms of ``joints``;
    given ``power_ref`` [W], also the term "power": the total positive power of ``joints``,
    sum_j max(0, tau_j qdot_j), over ``power_ref`` (a ratio like the torques')."""
    v_x, _, v_z = record.v_WCcm[-1]
    z = record.p_WCcm[-1, 2]
    vz2 = v_z**2 + 2 * G * (z - z_ref)
    if vz2 < 0:  # the apex lies below z_ref: report the (negative) shortfall continuously
        v_ref = -math.sqrt(-vz2)
    else:
        v_ref = math.copysign(math.sqrt(vz2), v_z)
    pitch = record.q[-1, record.q_names.index("base_pitch")] + sum(
        record.q[-1, record.q_names.index(j)] for j in PELVIS_CHAIN
    )
    idx = [record.tau_names.index(j) for j in joints]
    tau = record.tau[:, idx]
    ratio = torque_ratio(tau, joints)
    lower, upper = torque_bounds(joints)
    normalised = tau / np.where(tau >= 0, upper, -lower)
    soft = {j: soft_peak(ratio[:, k], rho) for k, j in enumerate(joints)}
    peaks = {j: float(ratio[:, k].max()) for k, j in enumerate(joints)}
    if power_ref is not None:
        power = total_positive_power(record.power[:, idx]) / power_ref
        soft[POWER_TERM], peaks[POWER_TERM] = soft_peak(power, rho), float(power.max())
    return Outcome(
        ok=True,
        goals=dict(H_back=float(record.H_back[-1]), v_x=float(v_x), v_z_ref=float(v_ref),
                   v_z=float(v_z), z_cm=float(z), takeoff_time=float(record.t[-1]),
                   pelvis_pitch=math.remainder(float(pitch), 2 * math.pi)),
        soft_peaks=soft,
        peaks=peaks,
        effort=float(np.mean(np.sum(normalised**2, axis=1))),
    )  # fmt: skip


def takeoff_for_rotations(rotations: float, v_z: float | None = None, ref=None) -> dict:
    """The take-off (H_back, v_z) the flight needs for ``rotations`` backward turns.

    First-order model calibrated on a reference flight ``ref`` (default: the showcase's, which
    lands 4 tucked rotations): rotations = H T <1/I> / (2 pi) with the flight time T
    proportional to v_z (landing near the take-off height) and the same tuck pattern (same mean
    inverse inertia <1/I>), so H = H_ref (N / N_ref) (v_z_ref / v_z). ``v_z`` defaults to the
    reference's. A check against the flight itself is the flight phase's job."""
    ref = ref or SHOWCASE_TAKEOFF
    v_z = ref["v_z"] if v_z is None else float(v_z)
    if not (rotations > 0 and v_z > 0):
        raise ValueError(f"need rotations > 0 and v_z > 0, got {rotations}, {v_z}")
    H = ref["H_back"] * rotations / ref["rotations"] * ref["v_z"] / v_z
    return dict(H_back=H, v_z_ref=v_z)


def push_off_problem(parameters, targets: dict, base=None, cost="peak", tol=0.005,
                     z_ref=None, max_wall=300.0, power_ref=None,
                     pitch_band=None, v_x_band=None) -> ProgramProblem:  # fmt: skip
    """A ProgramProblem on the push-off ``base`` (default PushOffConfig()).

    ``parameters``: list of (name, lower, upper, scale); the start is the base's value
    (clipped to the bounds).
    ``targets``: goal name -> target value (H_back, v_x, v_z_ref).
    ``power_ref`` [W]: the peak cost also bounds the total positive joint power over it (the
    term "power"), so the largest ratio to a human bound, torque or power, is minimised.
    ``pitch_band`` (lo, hi) [rad]: the take-off's pelvis pitch within it (the goal
    ``pelvis_pitch``, its middle to half its width). ``v_x_band`` (lo, hi) [m/s]: the
    take-off's horizontal CoM velocity within it (the goal ``v_x``, the same way): how much of
    the touchdown's travel the push-off brakes."""
    from drakesynth.phases.support import PushOffConfig

    base = base or PushOffConfig()
    # a base value outside a parameter's bounds starts at the nearer bound
    params = [Parameter(n, min(max(start_value(base, n), lo), hi), lo, hi, s)
              for n, lo, hi, s in parameters]  # fmt: skip
    unknown = set(targets) - {"H_back", "v_x", "v_z_ref"}
    if unknown:
        raise ValueError(f"unknown take-off goals {sorted(unknown)}; use H_back, v_x, v_z_ref")
    goals = [Goal(n, float(t), tol) for n, t in targets.items()]
    for name, what, band in (("pelvis_pitch", "pitch", pitch_band), ("v_x", "v_x", v_x_band)):
        if band is None:
            continue
        if name in targets:
            raise ValueError(f"the take-off {what} is given both as a target and as a band")
        lo, hi = (float(x) for x in band)
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ValueError(f"the take-off {what} band needs finite lo < hi, got {lo}, {hi}")
        goals.append(Goal(name, 0.5 * (lo + hi), 1.0, 0.5 * (hi - lo)))
    if power_ref is not None and not (math.isfinite(power_ref) and power_ref > 0):
        raise ValueError(f"power_ref must be a positive power in W, got {power_ref}")
    forward = PushOffForward(base, z_ref=SHOWCASE_TAKEOFF["z_cm"] if z_ref is None else z_ref,
                             max_wall=max_wall, power_ref=power_ref)  # fmt: skip
    terms = tuple(MUSCLE_JOINTS) + ((POWER_TERM,) if power_ref is not None else ())
    return ProgramProblem(params, goals, forward, terms, cost=cost)


def start_value(base, name: str) -> float:
    configure(base, {name: 0.0})  # validates the name
    head, _, joint = name.partition(".")
    if head == "crouch_fractions":  # unset: the shared crouch time
        return float(base.crouch_fractions.get(joint, base.crouch_fraction))
    return {**program_values(base), **touchdown_values(base)}[name]
