"""The hands' grip on the shins as a prescribed internal force of the flight (METHOD.md eq. 8).

An optimised flight with a grip (drakesynth.optimize.flight_ocp: hand point A on a shank point
B over a range of knots) finds the force f_WA(t) of the shin on the hand, and -f_WA on the
shin. The synthesis of the same flight applies it as a known generalized force, so that the
hinge torques it solves for are the ones that hold the tuck *together with* the hands:

    tau_grip = J_A^T f_WA - J_B^T f_WA = (J_A - J_B)^T f_WA                     (nv,)

J_A: translational Jacobian (3 x nv, wrt v, world frame) of the hand point A; J_B: that of
the shank's material point at A's world position (the shin under the hand). Both forces act
at the one world point p_WA, so the pair has neither a net force nor a net moment and leaves
the momenta of the flight unchanged wherever the synthesised hand is. (At the optimised grip
p_WA = p_WB, B = ``p_BQ``; between the knots the synthesis may carry the hand a few cm off it.
With -f_WA applied at p_BQ instead, the pair's moment (p_WA - p_WB) x f_WA turned an earlier
grip flight's synthesis to 3.944 rotations against the optimisation's 3.989.)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import LeafSystem


@dataclass
class GripProfile:
    """f_WA(t) [N, (x, z)] at the times ``t`` [s since take-off], first-order hold between
    them and zero outside [t[0], t[-1]]; A is ``p_AQ`` on ``body_a`` (the hand), B ``p_BQ``
    on ``body_b`` (the shank)."""

    t: np.ndarray  # (K,)
    f: np.ndarray  # (K, 2)
    body_a: str = "hand"
    p_AQ: tuple = (0.0, 0.0, -0.09)
    body_b: str = "shank"
    p_BQ: tuple = (0.0, 0.0, 0.25)

    def __post_init__(self):
        self.t, self.f = np.asarray(self.t, float), np.asarray(self.f, float).reshape(-1, 2)
        if len(self.t) < 2 or len(self.t) != len(self.f) or np.any(np.diff(self.t) <= 0):
            raise ValueError("GripProfile needs >= 2 increasing times and one (f_x, f_z) each")
        if not (np.isfinite(self.t).all() and np.isfinite(self.f).all()):
            raise ValueError("GripProfile holds NaN or inf")

    def force(self, t: float) -> np.ndarray:
        """f_WA (3,) at ``t`` [s since take-off]."""
        if t < self.t[0] or t > self.t[-1]:
            return np.zeros(3)
        fx, fz = (np.interp(t, self.t, self.f[:, k]) for k in range(2))
        return np.array([fx, 0.0, fz])

    def as_dict(self) -> dict:
        return dict(t=self.t.tolist(), f=self.f.tolist(), body_a=self.body_a,
                    p_AQ=list(self.p_AQ), body_b=self.body_b, p_BQ=list(self.p_BQ))  # fmt: skip


class GripForce(LeafSystem):
    """Input "state" (plant nq + nv); outputs "generalized_force" (nv): tau_grip of the module
    docstring at the context's time minus ``t0`` (the take-off), and "f_WHand" (3): f_WA."""

    def __init__(self, plant, instance, profile: GripProfile, t0: float):
        super().__init__()
        self._plant, self._profile, self._t0 = plant, profile, float(t0)
        self._context = plant.CreateDefaultContext()
        self._frame_a = plant.GetBodyByName(profile.body_a, instance).body_frame()
        self._frame_b = plant.GetBodyByName(profile.body_b, instance).body_frame()
        nx = plant.num_positions() + plant.num_velocities()
        self.state_port = self.DeclareVectorInputPort("state", nx)
        self.force_port = self.DeclareVectorOutputPort(
            "generalized_force", plant.num_velocities(), self.CalcGeneralizedForce,
            {self.time_ticket(), self.state_port.ticket()},
        )  # fmt: skip
        self.hand_port = self.DeclareVectorOutputPort(
            "f_WHand", 3, self.CalcHandForce, {self.time_ticket()}
        )

    def CalcHandForce(self, context, output):
        output.SetFromVector(self._profile.force(context.get_time() - self._t0))

    def CalcGeneralizedForce(self, context, output):
        f_WA = self._profile.force(context.get_time() - self._t0)
        if not f_WA.any():
            output.SetFromVector(np.zeros(self._plant.num_velocities()))
            return
        self._plant.SetPositionsAndVelocities(self._context, self.state_port.Eval(context))
        output.SetFromVector(grip_jacobian(self._plant, self._context, self._frame_a,
                                           self._frame_b, self._profile).T @ f_WA)  # fmt: skip


def grip_jacobian(plant, context, frame_a, frame_b, profile: GripProfile) -> np.ndarray:
    """J_A - J_B (3 x nv) wrt v, world frame: A the hand point ``p_AQ``, B the point of
    ``frame_b`` at A's world position (module docstring)."""
    world = plant.world_frame()
    p_AQ = np.asarray(profile.p_AQ, float)
    p_WA = frame_a.CalcPoseInWorld(context) @ p_AQ
    p_BA = frame_b.CalcPoseInWorld(context).inverse() @ p_WA

    def jac(frame, p):
        return plant.CalcJacobianTranslationalVelocity(
            context, JacobianWrtVariable.kV, frame, p, world, world
        )

    return jac(frame_a, p_AQ) - jac(frame_b, p_BA)
