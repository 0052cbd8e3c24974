"""The showcase's push-off programs, found by the program optimisation, as package data.

``drakesynth/studies/data/showcase_push_off.json`` holds the quartic-span parameters (METHOD.md
section 6; names as in ``drakesynth.optimize.push_off_problem.configure``) and the touchdown
they were found for: the take-off the 4-rotation flight needs with the least peak torque ratio
the optimisation reached. The main job's push-off runs them from that touchdown on the phase's
clock up to the take-off event.

The touchdown lies inside the published tumbling ranges (drakesynth.outputs.tumbling_ranges):
CoM velocity (-4.6, -0.8) m/s, central momentum 125 kg m^2/s, above the 120 the flight needs,
so the momentum falls in contact (the paper's Fig. 7). The file was found in 18 min on one
core by (the command its ``regenerate`` entry keeps)::

    python systems/optimize_push_off.py --out <folder> \
        --start drakesynth/studies/data/showcase_push_off_start.json \
        --touchdown -4.6 -0.8 125 --foot-pitch -0.556754 \
        --param contact_time=0.1:0.23:0.02 --param touchdown_rates.knee=0:12:2 \
        --param touchdown_rates.hip=-4:12:2 --param touchdown.foot_pitch=-0.7:-0.2:0.1 \
        --param touchdown_rates.ankle=-4:8:2 --max-evaluations 200 --max-iterations 30

(201 syntheses; peak torque ratio 9.51 -> 5.80, the lumbar 2 ms after touchdown; every
take-off goal met). ``showcase_push_off_start.json`` is the random draw nearest the take-off
goals among 47 from that touchdown (uniform over contact time, crouch fraction, the touchdown
rates of knee, hip and ankle, the crouch knee and hip, the take-off ankle and knee and the foot
pitch). From there the previous showcase's programs (found from the slower touchdown
(-3.81, -0.5) m/s, H 49.4, whose momentum rose in contact) hit the platform at 12.6 body
weights and took off after 0.08 s. ``--start drakesynth/studies/data/showcase_push_off.json``
with the same options but no ``--foot-pitch`` continues from the packaged file (its foot pitch
is one of its parameters; ``--foot-pitch`` would override it). Measured from the same start with the
take-off v_z raised to 4.12 m/s (``--v-z 4.12``, 251 syntheses): 5.98 at best. The flight
programs of its take-off are ``showcase_flight.json`` (drakesynth.studies.flight_programs says
how they were made).
"""

from __future__ import annotations

from pathlib import Path

SHOWCASE_PUSH_OFF = Path(__file__).parent / "data" / "showcase_push_off.json"


def push_off_config(path: Path | None = SHOWCASE_PUSH_OFF, base=None):
    """The PushOffConfig ``base`` (default PushOffConfig()) with the parameters of ``path`` (a
    push_off_parameters.json; None: ``base`` unchanged). Raises ValueError for a file that is
    not one."""
    from drakesynth.optimize.push_off_files import load_parameters
    from drakesynth.optimize.push_off_problem import configure
    from drakesynth.phases.support import PushOffConfig

    base = base or PushOffConfig()
    return base if path is None else configure(base, load_parameters(path))
