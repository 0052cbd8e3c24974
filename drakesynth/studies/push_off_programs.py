"""The showcase's push-off programs, found by the program optimisation, as package data.

``drakesynth/studies/data/showcase_push_off.json`` holds the quartic-span parameters (METHOD.md
section 6; names as in ``drakesynth.optimize.push_off_problem.configure``) that the push-off
optimisation found from the default touchdown: the take-off the 4-rotation flight needs with
the least peak torque ratio it reached. The main job's push-off runs them on the phase's clock
up to the take-off event. Both showcase data files (these programs and the flight programs
of their take-off, drakesynth.studies.flight_programs) are regenerated together, in about an
hour on one core, by::

    python systems/rotations_limit.py --rotations 4 --out results/showcase
    cp results/showcase/push_off_4/push_off_parameters.json \
        drakesynth/studies/data/showcase_push_off.json
    cp results/showcase/flight_programs_4.json drakesynth/studies/data/showcase_flight.json

(the push-off optimisation starts from the packaged file itself: ``--start`` to change that).
The packaged file was found by ``systems/optimize_push_off.py --start`` from the previous
packaged file with the take-off rates of shoulder and lumbar bounded (``takeoff_rates.shoulder``
<= 8, ``takeoff_rates.lumbar`` <= 3 rad/s: faster ones the flight cannot stop within the
shoulder's range); 60 syntheses, peak ratio 2.86 (lumbar), every take-off goal met.
"""

from __future__ import annotations

from pathlib import Path

SHOWCASE_PUSH_OFF = Path(__file__).parent / "data" / "showcase_push_off.json"


def push_off_config(path: Path | None = SHOWCASE_PUSH_OFF, base=None):
    """The PushOffConfig ``base`` (default PushOffConfig()) with the parameters of ``path`` (a
    push_off_parameters.json; None: ``base`` unchanged). Raises ValueError for a file that is
    not one."""
    from drakesynth.optimize.push_off_problem import configure
    from drakesynth.optimize.push_off_study import load_parameters
    from drakesynth.phases.support import PushOffConfig

    base = base or PushOffConfig()
    return base if path is None else configure(base, load_parameters(path))
