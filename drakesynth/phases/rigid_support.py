"""Support on a rigid floor: the foot held by physical point constraints (METHOD.md eqs. 4, 8).

The floor is unilateral. While a foot point is on it, its position is a physical constraint
(P rows: heel and toe in x and z) whose multiplier is the floor's reaction on the point,
F_WPoint = -lambda. With both points down their x rows are dependent (the foot is rigid): the
rank-revealing solve keeps one, so the horizontal reaction is carried by one point and only
the feet's total horizontal force is meaningful. When a point's normal reaction falls to zero
a witness function stops the
simulation at that instant and the point is released (heel-off, then toe-off = take-off). The
muscular hinges follow the caller's programs on the phase's own clock (t = 0 at the phase's
start); the foot arch is held at its rest posture by programs, so the foot is one rigid
superelement here (its holding torques are reported apart, not as muscle torques). Internal
torques only: L = the base rows, R = 0, so the whole-body CoM and momentum theorems hold with
the floor's reactions as the only external forces besides gravity.

Shapes: the synthesizer's multipliers are [lambda (p); mu (k)] over the stacked rows [P; Q];
per-point forces in the record are (N, 3) world vectors.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import (
    EventStatus,
    LeafSystem,
    PublishEvent,
    WitnessFunctionDirection,
)

from drakesynth.engine.constraints import CoordinateProgram, PointPosition
from drakesynth.engine.programs import ConstantProgram
from drakesynth.engine.synthesis import MotionSynthesizer, StabilizationConfig, connect_synthesizer
from drakesynth.errors import StudyError
from drakesynth.model.plant import ARCH_JOINTS, HINGES, contact_frames, make_plant
from drakesynth.outputs.record import MotionRecord, record_from_states

#: Foot points held by the floor, with the world axes each constraint fixes.
FLOOR_POINTS = {"heel": "xz", "toe": "xz"}


@dataclass
class RigidSupportConfig:
    integrator: str = "runge_kutta3"
    accuracy: float = 1e-6
    sample_period: float = 0.005  # s
    max_time: float = 2.0  # s of support at the most
    max_wall_time: float = 120.0  # s
    mu: float = 1.0  # friction coefficient the reactions are checked against
    stabilization: StabilizationConfig = field(default_factory=StabilizationConfig)
    #: the points held (contact point name -> world axes held), released one by one
    points: dict = field(default_factory=lambda: dict(FLOOR_POINTS))


@dataclass
class RigidSupportRun:
    record: MotionRecord
    takeoff_state: np.ndarray  # (nq + nv) at toe-off
    takeoff_time: float
    events: list  # (time, text): heel-off, toe-off
    arch_torque: np.ndarray  # (N, 4) torques holding the arch at rest [N m]
    friction_ratio_max: float  # max |F_x| / F_z of the feet over samples with F_z >= 5 % BW


class FloorReactionWitness(LeafSystem):
    """Witnesses of the floor's normal reaction on each held point, F_z = -lambda_z.

    Input "multipliers" (m,). One witness per held point, triggered when F_z goes from
    positive to non-positive; its event stops the simulation (ReachedTermination)."""

    def __init__(self, num_multipliers: int, z_rows: dict):
        super().__init__()
        self.multipliers_port = self.DeclareVectorInputPort("multipliers", num_multipliers)
        self.released = None
        self._witnesses = [
            self.MakeWitnessFunction(
                f"{point} leaves the floor",
                WitnessFunctionDirection.kPositiveThenNonPositive,
                lambda context, row=row: -self.multipliers_port.Eval(context)[row],
                PublishEvent(lambda context, event, point=point: self._release(point)),
            )
            for point, row in z_rows.items()
        ]

    def _release(self, point):
        self.released = point
        return EventStatus.ReachedTermination(self, f"{point} leaves the floor")

    def DoGetWitnessFunctions(self, context):
        return self._witnesses


def floor_constraints(plant, context, points, axes_of=None) -> list[PointPosition]:
    """PointPosition constraints holding ``points`` where they are, along the axes
    ``axes_of[point]`` (default FLOOR_POINTS)."""
    axes_of = FLOOR_POINTS if axes_of is None else axes_of
    frames = contact_frames(plant)
    out = []
    for point in points:
        frame = frames[point]
        p_BQ = frame.GetFixedPoseInBodyFrame().translation()
        p_WQ = frame.CalcPoseInWorld(context).translation()
        axes = axes_of[point]
        target = np.array([p_WQ["xyz".index(a)] for a in axes])
        hold = (target, np.zeros(len(axes)), np.zeros(len(axes)))
        out.append(PointPosition(frame.body().name(), p_BQ, axes, lambda t, h=hold: h, point))
    return out


class _Stage:
    """The diagram of one contact stage: the held points, the programs, the witnesses."""

    def __init__(self, x, t, held, programs, config):
        self.setup = make_plant(time_step=0.0, platform=False)
        self.points = config.points
        plant, builder = self.setup.plant, self.setup.builder
        ctx = plant.CreateDefaultContext()
        plant.SetPositionsAndVelocities(ctx, x)
        arch = [CoordinateProgram(j, ConstantProgram(0.0), name=f"{j} held") for j in ARCH_JOINTS]
        self.synth = builder.AddSystem(
            MotionSynthesizer(plant, programs=[*arch, *programs],
                              constraints=floor_constraints(plant, ctx, held, config.points),
                              model_instance=self.setup.human, stabilization=config.stabilization)
        )  # fmt: skip
        connect_synthesizer(builder, plant, self.synth)
        self.row_of, self.num_p = {}, 0  # (point, axis) -> row of lambda
        for point in held:
            for k, axis in enumerate(config.points[point]):
                self.row_of[point, axis] = self.num_p + k
            self.num_p += len(config.points[point])
        z_rows = {point: self.row_of[point, "z"] for point in held}
        self.witness = builder.AddSystem(FloorReactionWitness(len(self.synth.row_names), z_rows))
        builder.Connect(self.synth.GetOutputPort("multipliers"), self.witness.multipliers_port)
        self.simulator = Simulator(builder.Build())
        self.context = self.simulator.get_mutable_context()
        self.context.SetTime(t)
        self.context.SetAccuracy(config.accuracy)
        self.plant_context = plant.GetMyMutableContextFromRoot(self.context)
        plant.SetPositionsAndVelocities(self.plant_context, x)
        ResetIntegratorFromFlags(self.simulator, config.integrator, config.sample_period)
        self.simulator.get_mutable_integrator().set_target_accuracy(config.accuracy)
        self.simulator.Initialize()
        self.synth_context = self.synth.GetMyContextFromRoot(self.context)

    def normal_reactions(self) -> dict:
        lam = self.synth.EvalResult(self.synth_context).lam
        return {p: -lam[row] for (p, axis), row in self.row_of.items() if axis == "z"}

    def sample(self, rows) -> None:
        res = self.synth.EvalResult(self.synth_context)
        rows["t"].append(self.context.get_time())
        rows["x"].append(np.array(self.setup.plant.GetPositionsAndVelocities(self.plant_context)))
        rows["vdot"].append(res.vdot.copy())
        tau = self.synth.GetOutputPort("joint_torques").Eval(self.synth_context)
        rows["tau"].append(np.array(tau))
        rows["res"].append(float(np.abs(res.position_residual[self.num_p :]).max(initial=0.0)))
        for point in self.points:
            f = np.zeros(3)
            for (p, axis), row in self.row_of.items():
                if p == point:
                    f["xyz".index(axis)] = -res.lam[row]
            rows[point].append(f)


def start_sample(x0, programs, config: RigidSupportConfig | None = None) -> dict:
    """The synthesis at the start state ``x0`` (t = 0), before any step: ``tau`` (13,) in
    HINGES order, ``vdot`` (16,) and each held point's floor reaction (3,) by name."""
    config = config or RigidSupportConfig()
    stage = _Stage(np.asarray(x0, float), 0.0, list(config.points), programs, config)
    rows = {k: [] for k in ("t", "x", "vdot", "tau", "res", *config.points)}
    stage.sample(rows)
    return {k: v[0] for k, v in rows.items() if k not in ("t", "x", "res")}


def simulate_rigid_support(x0, programs, config: RigidSupportConfig | None = None):
    """From state ``x0`` at t = 0 with the held points (default heel and toe) on the floor
    until the last one leaves it.

    ``programs``: program constraints (e.g. CoordinateProgram of the muscular hinges, a
    ComPosition), on the phase clock. Returns a RigidSupportRun."""
    config = config or RigidSupportConfig()
    rows = {k: [] for k in ("t", "x", "vdot", "tau", "res", *config.points)}
    held, events, t, x = list(config.points), [], 0.0, np.asarray(x0, float)
    start = time.perf_counter()
    while held:
        stage = _Stage(x, t, held, programs, config)
        reactions = stage.normal_reactions()
        released = min(reactions, key=reactions.get) if min(reactions.values()) <= 0 else None
        if released is None and not rows["t"]:  # (a point that starts unloaded leaves at once;
            stage.sample(rows)  # a later stage starts at the previous one's last sample)
        while released is None:
            if t >= config.max_time or time.perf_counter() - start > config.max_wall_time:
                raise StudyError(
                    f"no take-off within {config.max_time} s of support (or the wall-time "
                    f"budget {config.max_wall_time} s): the programs never unload {held}; "
                    "push off harder or end the programs sooner"
                )
            stage.simulator.AdvanceTo(min(t + config.sample_period, config.max_time))
            t = stage.context.get_time()
            stage.sample(rows)
            released = stage.witness.released
        events.append((t, f"{released} off"))
        held.remove(released)
        x = rows["x"][-1] if rows["x"] else x
    return _finish(stage.setup.plant, stage.setup.human, rows, events, config.points)


def _finish(plant, instance, rows, events, points) -> RigidSupportRun:
    x = np.array(rows["x"])
    nq = plant.num_positions()
    tau = np.array(rows["tau"])
    v_hinge = x[:, nq:][:, [plant.GetJointByName(j).velocity_start() for j in HINGES]]
    forces = {p: np.array(rows[p]) for p in points}
    arch = [HINGES.index(j) for j in ARCH_JOINTS]
    tau_muscle = tau.copy()
    tau_muscle[:, arch] = 0.0  # the arch's holding torques are not muscular: kept apart
    fz = sum(f[:, 2] for f in forces.values())
    fx = sum(f[:, 0] for f in forces.values())
    weight = (
        plant.CalcTotalMass(plant.CreateDefaultContext(), [instance])
        * -plant.gravity_field().gravity_vector()[2]
    )
    loaded = fz >= 0.05 * weight  # near take-off F_z -> 0 and the ratio says nothing
    record = record_from_states(
        plant, rows["t"], x, np.array(rows["vdot"]), tau_muscle, tau_muscle * v_hinge,
        "support", instance, contact_force=forces, residual_max=np.array(rows["res"]),
    )  # fmt: skip
    return RigidSupportRun(
        record=record, takeoff_state=x[-1].copy(), takeoff_time=float(rows["t"][-1]),
        events=events, arch_torque=tau[:, arch],
        friction_ratio_max=float(np.max(np.abs(fx[loaded]) / fz[loaded], initial=0.0)),
    )  # fmt: skip
