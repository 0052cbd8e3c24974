"""The flight optimisation's bound on the total positive joint power (its own file: at about
2 min it is the suite's longest test, and pytest-xdist balances whole files)."""

import numpy as np
import pytest

from drakesynth.optimize.flight_ocp import FlightGoal, FlightOcpConfig
from drakesynth.optimize.flight_study import optimise_flight

HORIZON = FlightGoal(horizon=0.25, landing_tolerance=0.05, upright_tolerance_deg=2.0)


def test_power_limit_holds_the_total_positive_power_at_every_knot_and_midpoint(short_flight):
    x0, run = short_flight
    free = optimise_flight(x0, 0.0, HORIZON, FlightOcpConfig(knots=7, torque_scale=5.0),
                           run=run, progress=None)  # fmt: skip
    act = free.plants.actuated_v

    def knot_power(sol):
        return np.clip(sol.u * sol.v[:, act], 0.0, None).sum(axis=1)

    def midpoint_power(sol):  # Hermite-Simpson: u_c = (u0 + u1) / 2, v_c the cubic's
        v, a, h = sol.v[:, act], sol.a[:, act], sol.t[1] - sol.t[0]
        v_c = 0.5 * (v[:-1] + v[1:]) + h / 8 * (a[:-1] - a[1:])
        return np.clip(0.5 * (sol.u[:-1] + sol.u[1:]) * v_c, 0.0, None).sum(axis=1)

    peak = max(knot_power(free.solution).max(), midpoint_power(free.solution).max())
    limit = 0.6 * peak
    config = FlightOcpConfig(knots=7, torque_scale=5.0, power_limit_w=limit)
    bounded = optimise_flight(x0, 0.0, HORIZON, config, run=run, progress=None)
    assert bounded.solution.status == "kSolutionFound"
    assert knot_power(bounded.solution).max() <= limit * (1 + 1e-6)
    assert midpoint_power(bounded.solution).max() <= limit * (1 + 1e-6)
    assert bounded.check["dynamics_rel_knots"] <= 1e-6
    with pytest.raises(ValueError, match="power_limit_w must be a positive power"):
        FlightOcpConfig(power_limit_w=-1.0)
    # the same limit reached by continuation on the power bound: a stage at 0.8 x the free
    # peak first (at the torque scale, no torque continuation given), then the limit
    # (2000 iterations: on one machine a stage of this path ran into the default 500)
    config = FlightOcpConfig(knots=7, torque_scale=5.0, power_limit_w=limit, max_iterations=2000,
                             power_continuation=(0.8 * peak,))  # fmt: skip
    messages = []
    cont = optimise_flight(x0, 0.0, HORIZON, config, run=run, progress=messages.append)
    assert [(s[0], s[4]) for s in cont.stages] == [(5.0, 0.8 * peak), (5.0, limit)]
    assert f"continuation: solving at 5 x the published maxima, total positive power <= " \
           f"{0.8 * peak:.0f} W ..." in messages  # fmt: skip
    assert knot_power(cont.solution).max() <= limit * (1 + 1e-6)
