"""Recording the support phase: a simulator monitor, and the samples as a MotionRecord.

Per sample the recorder keeps apart what acts on the hinges: the synthesizer's feed-forward
torques U_syn (its ``joint_torques``, 13, zero on the passive arch) and the arch's eq. (3)
torques U2 (4); nothing else acts on a hinge (check_wiring refuses anything else). It also keeps
the per-point contact forces, their centroids and moments, the platform panel's deflection and
the power of the generalized contact forces on the human.
"""

from __future__ import annotations

import time

import numpy as np
from pydrake.systems.framework import EventStatus

from drakesynth.model.plant import ARCH_JOINTS, CONTACT_POINTS, HINGES
from drakesynth.outputs.record import MotionRecord, kinematic_series, position_names
from drakesynth.phases.platform_contact import PANEL_JOINT, point_forces


class SupportRecorder:
    """Simulator monitor: one sample after every integration step; ends the simulation at the
    take-off witness's event, at ``max_time`` or at the wall-time budget.

    ``forces(plant, plant_context, synthesis_result)``, if given, replaces the hydroelastic
    per-point forces (e.g. feet held by constraints: their multipliers)."""

    def __init__(self, setup, names, synth, u2_system, forces=None):
        self._setup, self._names = setup, names
        self._synth, self._u2, self._forces = synth, u2_system, forces
        plant = setup.plant
        self._panel = (
            plant.GetJointByName(PANEL_JOINT, setup.platform)
            if setup.platform is not None and plant.HasJointNamed(PANEL_JOINT, setup.platform)
            else None
        )
        self.samples, self.max_time, self.wall_deadline, self.witness = [], np.inf, np.inf, None

    def reset(self, max_time, max_wall, witness) -> None:
        self.samples.clear()
        self.max_time, self.witness = max_time, witness
        self.wall_deadline = np.inf if max_wall is None else time.perf_counter() + max_wall

    @property
    def took_off(self) -> bool:
        return self.witness is not None and self.witness.takeoff_time is not None

    def __call__(self, root_context) -> EventStatus:
        setup = self._setup
        plant, human = setup.plant, setup.human
        pc = plant.GetMyContextFromRoot(root_context)
        synth_ctx = self._synth.GetMyContextFromRoot(root_context)
        res = self._synth.EvalResult(synth_ctx)
        if self._forces is not None:
            forces = self._forces(plant, pc, res)
        else:
            forces = point_forces(plant.get_contact_results_output_port().Eval(pc), self._names)
        v = plant.GetVelocities(pc, human)
        contact_power = 0.0
        if setup.platform is not None:
            tau_c = plant.get_generalized_contact_forces_output_port(human).Eval(pc)
            contact_power = float(tau_c @ v)
        t = root_context.get_time()
        self.samples.append(
            dict(
                t=t,
                x=plant.GetPositionsAndVelocities(pc, human).copy(),
                force={n: f[0] for n, f in forces.items()},
                centroid={n: f[1] for n, f in forces.items()},
                moment={n: f[2] for n, f in forces.items()},
                feedforward=self._synth.GetOutputPort("joint_torques").Eval(synth_ctx).copy(),
                u2=np.array(self._u2.GetOutputPort("joint_torques").Eval(
                    self._u2.GetMyContextFromRoot(root_context))),
                residual=float(np.abs(res.position_residual).max(initial=0.0)),
                panel=(self._panel.get_translation(pc), self._panel.get_translation_rate(pc))
                if self._panel is not None else (0.0, 0.0),
                contact_power=contact_power,
            )
        )  # fmt: skip
        if not all(np.isfinite(f[0]).all() for f in forces.values()):
            return EventStatus.Failed(plant, f"contact force is not finite at t={t}")
        if self.took_off:
            return EventStatus.ReachedTermination(plant, "take-off")
        if t >= self.max_time or time.perf_counter() > self.wall_deadline:
            return EventStatus.ReachedTermination(plant, "support phase reached its budget")
        return EventStatus.Succeeded()


def to_record(setup, samples, arch_passive=True) -> tuple[MotionRecord, dict]:
    """The samples as a MotionRecord (phase 0 = support) and the series kept apart:
    ``feedforward`` (N, 13) the synthesizer's torques, ``passive`` (N, 13) the arch's eq. (3)
    torques (zero on the muscular hinges), ``panel`` (N, 2) deflection [m] and rate [m/s],
    ``contact_power`` (N,) [W]. The record's tau is their sum (disjoint hinges when
    ``arch_passive``: the synthesizer held the arch in L; otherwise the arch's torque is the
    synthesized one plus eq. (3)'s); vdot is a finite difference of v (the recorder samples
    states, not accelerations)."""
    plant, human = setup.plant, setup.human
    t = np.array([s["t"] for s in samples])
    x = np.array([s["x"] for s in samples])
    nq = plant.num_positions(human)
    context = plant.CreateDefaultContext()
    full = np.zeros((len(x), plant.num_positions() + plant.num_velocities()))
    for i, xi in enumerate(x):
        plant.SetPositionsAndVelocities(context, human, xi)
        full[i] = plant.GetPositionsAndVelocities(context)
    series = kinematic_series(plant, context, full, human)
    feedforward = np.array([s["feedforward"] for s in samples])
    arch = [HINGES.index(j) for j in ARCH_JOINTS]
    # eq. (8) with the arch rows in L keeps U_syn off the arch to round-off (a program on a
    # combination of coordinates, e.g. the shank's world angle, has arch entries in its row)
    scale = 1e-9 * max(1.0, np.abs(feedforward).max())
    if arch_passive and np.abs(feedforward[:, arch]).max(initial=0.0) > scale:
        raise RuntimeError("the synthesizer put torque on a passive arch hinge")
    passive = np.zeros_like(feedforward)
    passive[:, arch] = np.array([s["u2"] for s in samples])
    tau = feedforward + passive
    rates = x[:, nq:][:, [plant.GetJointByName(j, human).velocity_start() for j in HINGES]]
    vdot = np.gradient(x[:, nq:], t, axis=0) if len(t) > 1 else np.zeros_like(x[:, nq:])
    record = MotionRecord(
        t=t, phase=np.zeros(len(t), int), q=x[:, :nq], v=x[:, nq:], vdot=vdot, tau=tau,
        power=tau * rates, p_WCcm=series["p_WCcm"], v_WCcm=series["v_WCcm"],
        H_back=series["H_back"], q_names=position_names(plant)[:nq], tau_names=list(HINGES),
        contact_force={n: np.array([s["force"][n] for s in samples]) for n in CONTACT_POINTS},
        p_WContact=series["p_WContact"],
        residual_max=np.array([s["residual"] for s in samples]),
    )  # fmt: skip
    extra = dict(
        feedforward=feedforward,
        passive=passive,
        panel=np.array([s["panel"] for s in samples], float),
        contact_power=np.array([s["contact_power"] for s in samples]),
    )
    return record, extra
