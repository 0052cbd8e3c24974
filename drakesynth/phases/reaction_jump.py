"""A rebound jump whose support reaction follows eq. (12) over [0, tau] (METHOD.md sec. 3).

The feet hold contact (physical constraints P: heel x, z and toe z at their touchdown places)
and are rigid here (the arch hinges are held at rest by programs: held feet leave the arch loop a
mechanism that eq. (3) alone lets fold into its barrier under body loads); those programs are
realised by torques on the arch hinges, so the arch is not kept in L here (kept there, the three
hold rows cannot also hold four arch hinges: the Gauss solve let the held foot slide off at
10 m/s within 0.07 s); the support reaction is the multipliers' force. Ankle, knee and hip
carry no joint program: the centre-of-mass theorem m a_cm = R(t) + m g (ComTheorem, x and z,
R = eq. 12) and a constant pelvis pitch take their place, so the internal torques shape the
reaction. Continuous plant, no platform.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable

from drakesynth.engine.constraints import ComTheorem, CoordinateProgram, PointPosition
from drakesynth.engine.programs import ConstantProgram
from drakesynth.engine.reaction_laws import ReactionLaw, reaction_z
from drakesynth.model.plant import (
    CONTACT_POINTS,
    HINGES,
    MUSCLE_JOINTS,
    base_velocity_indices,
    contact_frames,
    contact_point_positions,
    make_plant,
)
from drakesynth.phases.momentum_theorems import gravity_of
from drakesynth.phases.push_off import SupportResult, finish, set_touchdown
from drakesynth.phases.support_diagram import Integration, build_support, simulate

UPPER_BODIES = ("shank", "thigh", "pelvis", "abdomen", "thorax", "head", "upper_arm",
                "forearm", "hand")  # fmt: skip
REBOUND_POSTURE = {**{j: 0.0 for j in MUSCLE_JOINTS}, "ankle": -0.45, "knee": 1.1, "hip": -0.75}
FREE_JOINTS = ("ankle", "knee", "hip")  # driven by the CoM theorem and the pelvis pitch
#: Rows holding the (rigid) foot on the support: heel x, z and toe z pin its 3 coordinates.
HOLD_ROWS = {"heel": "xz", "toe": "z"}


@dataclass
class ReactionConfig:
    """The rebound: the body above moves down at ``v_down`` [m/s] at t = 0; A_1 follows from
    the wanted take-off velocity ``v_up`` by the law's impulse; the feet are released at tau."""

    tau: float = 0.30
    v_down: float = -1.0
    v_up: float = 1.5
    A_2: float = 0.5
    alpha_1: float = 1.0
    alpha_2: float = 4.0
    A_x: float = 0.0
    alpha_x: float = 1.0
    posture: dict = field(default_factory=lambda: dict(REBOUND_POSTURE))
    accuracy: float = 1e-6

    def laws(self, mass: float, g: float):
        xi = np.linspace(0.0, 1.0, 4001)
        shape = reaction_z(xi, 1.0, self.A_2, self.alpha_1, self.alpha_2)
        impulse = mass * (self.v_up - self.v_down) + mass * g * self.tau
        A_1 = impulse / (self.tau * np.trapezoid(shape, xi))
        law_z = ReactionLaw(0.0, self.tau, "z", A_1, self.A_2, self.alpha_1, self.alpha_2)
        law_x = ReactionLaw(0.0, self.tau, "x", A_1=A_1, A_x=self.A_x, alpha_x=self.alpha_x)
        return law_x, law_z


def held_forces(holds, instance):
    """Per-sample forces of the feet-holding constraints (PointPosition rows hold_<point>): the
    generalized force -J^T lambda is the point force F = -lambda per held axis."""

    def forces(plant, context, res) -> dict:
        out = {n: (np.zeros(3), np.full(3, np.nan), np.zeros(3)) for n in CONTACT_POINTS}
        row, points = 0, contact_point_positions(plant, context, instance)
        for hold in holds:
            F = np.zeros(3)
            for k, axis in enumerate(hold.axes):
                F["xyz".index(axis)] = -res.lam[row + k]
            row += hold.num_rows
            name = hold.name.removeprefix("hold_")
            out[name] = (F, points[name], np.zeros(3))
        return out

    return forces


def run_prescribed_reaction(cfg: ReactionConfig | None = None) -> SupportResult:
    """The rebound jump of ReactionConfig. The summary adds the law's peak, the largest / rms
    deviation of the realised vertical reaction (the multipliers) from it, and the held points
    whose normal force pulls (``pulling_points_n``: point -> least normal force [N], below
    -1 N): the law is met by the total, not point by point."""
    cfg = cfg or ReactionConfig()
    setup = make_plant(0.0, platform=False)
    plant, human = setup.plant, setup.human
    ctx = plant.CreateDefaultContext()
    x0 = set_touchdown(plant, ctx, human, cfg.posture, {}, (0.0, 0.0), 0.0)
    mass, g = plant.CalcTotalMass(ctx), float(np.linalg.norm(gravity_of(plant)))
    law_x, law_z = cfg.laws(mass, g)
    m_feet = mass - sum(plant.GetBodyByName(b, human).default_mass() for b in UPPER_BODIES)

    def force_z(t):  # what the feet must pass up for the support to push R(t)
        rz, rzd, rzdd = law_z(t)
        return rz - m_feet * g * (rz > 0.0), rzd, rzdd

    frames = contact_frames(plant, human)
    holds = [
        PointPosition(frames[n].body().name(), frames[n].GetFixedPoseInBodyFrame().translation(),
                      axes, [ConstantProgram(p) for p in contact_point_positions(plant, ctx)[n][
                          ["xyz".index(a) for a in axes]]], name=f"hold_{n}")
        for n, axes in HOLD_ROWS.items()
    ]  # fmt: skip
    theta = int(base_velocity_indices(plant, human)[2])
    pitch_coeffs = {theta: 1.0, "talocalcaneal": 1.0, **{j: 1.0 for j in FREE_JOINTS}}
    pitch = sum(cfg.posture.get(j, 0.0) for j in pitch_coeffs if isinstance(j, str))
    programs = [CoordinateProgram(j, ConstantProgram(cfg.posture.get(j, 0.0)))
                for j in HINGES if j not in FREE_JOINTS]  # fmt: skip
    programs += [
        CoordinateProgram(pitch_coeffs, ConstantProgram(pitch), name="pelvis_pitch"),
        ComTheorem([law_x, force_z], bodies=UPPER_BODIES, axes="xz", name="reaction_law"),
    ]
    systems = build_support(
        programs, Integration("runge_kutta3", cfg.accuracy), surface=False, constraints=holds,
        forces=held_forces(holds, human), passive_joints=(),
    )  # fmt: skip
    x0[plant.num_positions() :] = _descent_rates(plant, ctx, human, cfg.v_down)
    result = finish(systems, simulate(systems, x0, cfg.tau), mu=np.inf)
    rec = result.record
    Fz = sum(rec.contact_force[n][:, 2] for n in CONTACT_POINTS)
    Fx = sum(rec.contact_force[n][:, 0] for n in CONTACT_POINTS)
    law, peak = law_z.evaluate(rec.t)[0], float(law_z.evaluate(rec.t)[0].max())
    result.summary.update(
        law_peak_n=peak, law_A_1=law_z.A_1,
        reaction_error_max=float(np.abs(Fz - law).max() / peak),
        reaction_error_rms=float(np.sqrt(np.mean((Fz - law) ** 2)) / peak),
        horizontal_error_max=float(np.abs(Fx - law_x.evaluate(rec.t)[0]).max() / peak),
        min_vertical_reaction_n=float(Fz[1:-1].min()),
        # the held foot takes a moment as a heel-toe couple: a point may pull while the total
        # pushes (measured on the defaults: toe -1.8 kN at the end, heel -0.16 kN at t = 0)
        pulling_points_n={n: a["min_normal_n"] for n, a in result.summary["admissibility"].items()
                          if a["min_normal_n"] < -1.0},  # fmt: skip
        friction_ratio_max=float(np.max(np.abs(Fx[1:-1]) / np.maximum(Fz[1:-1], 1e-9))),
    )  # fmt: skip
    return result


def _descent_rates(plant, context, instance, v_down) -> np.ndarray:
    """Ankle, knee and hip rates that move the CoM at (0, v_down) with the feet at rest and
    the pelvis not turning (context holds the posture)."""
    W = plant.world_frame()
    J = plant.CalcJacobianCenterOfMassTranslationalVelocity(
        context, [instance], JacobianWrtVariable.kV, W, W
    )
    cols = [plant.GetJointByName(j, instance).velocity_start() for j in FREE_JOINTS]
    v = np.zeros(plant.num_velocities())
    v[cols] = np.linalg.solve(np.vstack([J[[0, 2]][:, cols], np.ones(3)]), [0.0, v_down, 0.0])
    return v
