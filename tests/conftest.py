"""Shared pytest configuration: headless plotting and the --runslow switch."""

import os

os.environ.setdefault("MPLBACKEND", "Agg")

import pytest  # noqa: E402


def pytest_addoption(parser):
    parser.addoption(
        "--runslow", action="store_true", default=False, help="also run the long studies (slow)"
    )


def pytest_configure(config):
    config.addinivalue_line("markers", "slow: long study, only with --runslow")


#: The default suite's longest files, longest first (their summed test times with
#: ``--durations=0``: 86, 69, 53, 48, 39, 23 s of about 450 s in all). ``tests/run.sh`` hands
#: whole files to the workers in collection order (``--dist loadfile --no-loadscope-reorder``),
#: so these start first and the short files fill in at the end. xdist's own order (most tests
#: first) put the two one- and two-test files of about 50 s last, where they could land on one
#: worker: the same suite took 239 s in one run and 299 s in the next.
LONGEST_FILES = (
    "test_optimize_flight.py",
    "test_somersault.py",
    "test_optimize_flight_power.py",
    "test_flight_invariants.py",
    "test_optimize_push_off.py",
    "test_sweep.py",
)


def file_rank(item) -> int:
    """The item's file's place in LONGEST_FILES (the other files after them, in their order)."""
    name = item.path.name
    return LONGEST_FILES.index(name) if name in LONGEST_FILES else len(LONGEST_FILES)


def pytest_collection_modifyitems(config, items):
    items.sort(key=file_rank)  # stable: each file keeps its tests' order
    if config.getoption("--runslow"):
        return
    skip_slow = pytest.mark.skip(reason="slow study: run with --runslow")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip_slow)


@pytest.fixture(scope="module")
def short_flight():
    """A one-rotation take-off (v_z 4 m/s, H 40 kg m^2/s) and its synthesised flight (the
    flight optimisation's short test problem)."""
    from drakesynth.model.plant import make_plant, set_posture
    from drakesynth.phases.flight import FlightConfig, rigid_takeoff_state, simulate_flight

    setup = make_plant(platform=False)
    plant, ctx = setup.plant, setup.plant.CreateDefaultContext()
    set_posture(plant, ctx, {"shoulder": 2.5, "ankle": 0.3}, base=(0.0, 0.03, 0.35))
    x0 = rigid_takeoff_state(plant, setup.human, plant.GetPositions(ctx), (-0.3, 4.0), 40.0)
    run = simulate_flight(x0, 0.0, 0.4, FlightConfig(rotations=1, sample_period=0.01), record=True)
    return x0, run
