"""drakesynth: synthesis of human motions with non-stationary constraints on Drake.

The handful of names most studies need; everything else lives in its module (see the README's
map of which module owns which equation).
"""

from drakesynth.constraints import (
    CentralAngularMomentum,
    ComPosition,
    CoordinateProgram,
    PointPosition,
)
from drakesynth.gauss import solve_rank_revealing
from drakesynth.parsing import ConfigureParser
from drakesynth.plant import make_plant, set_posture
from drakesynth.programs import QuarticSpan, chain_spans
from drakesynth.synthesis import MotionSynthesizer, connect_synthesizer
from drakesynth.viscoelastic import ViscoElasticJoints, ViscoElasticParams

__all__ = [
    "CentralAngularMomentum",
    "ComPosition",
    "ConfigureParser",
    "CoordinateProgram",
    "MotionSynthesizer",
    "PointPosition",
    "QuarticSpan",
    "ViscoElasticJoints",
    "ViscoElasticParams",
    "chain_spans",
    "connect_synthesizer",
    "make_plant",
    "set_posture",
    "solve_rank_revealing",
]
