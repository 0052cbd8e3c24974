"""Writers, readers and figures of a motion (drakesynth.outputs.results,
drakesynth.outputs.figures), on a physically consistent synthetic record: static standing
(weight on heel and toe), then a ballistic flight rotating at constant rate about the centre
of mass, all from the real plant."""

import csv
import json

import numpy as np
import pytest
from pydrake.multibody.tree import JacobianWrtVariable, MultibodyForces

from drakesynth.model.plant import (
    CONTACT_POINTS,
    HINGES,
    REFERENCE_POSTURE,
    TUCK_POSTURE,
    base_velocity_indices,
    contact_frames,
    hinge_velocity_indices,
    lowest_contact_height,
    make_plant,
    set_posture,
)
from drakesynth.outputs import results
from drakesynth.outputs.figures import make_figures, phase_boundaries, stick_frames
from drakesynth.outputs.record import PHASES, SERIES, MotionRecord, kinematic_series
from drakesynth.outputs.results import coordinate_unit, read_csv, read_results, write_results

G = 9.81


def _inverse_dynamics(plant, ctx, vdot, f_ext=None):
    """M vdot + C v - tau_g - sum J_i^T f_i (the generalized force the motion needs)."""
    forces = MultibodyForces(plant)
    plant.CalcForceElementsContribution(ctx, forces)
    for frame, f in (f_ext or {}).items():
        J = plant.CalcJacobianTranslationalVelocity(
            ctx, JacobianWrtVariable.kV, frame, [0, 0, 0], plant.world_frame(),
            plant.world_frame(),
        )  # fmt: skip
        forces.mutable_generalized_forces()[:] += J.T @ f
    return plant.CalcInverseDynamics(ctx, vdot, forces)


def ballistic_record(n_support=40, n_flight=200, t_flight=0.8, omega=2 * np.pi, vx=-0.3, vz=4.0):
    setup = make_plant(platform=False)
    plant, human = setup.plant, setup.human
    ctx = plant.CreateDefaultContext()
    ib, ih = base_velocity_indices(plant, human), hinge_velocity_indices(plant, human)
    mass = plant.CalcTotalMass(ctx)
    nq = plant.num_positions()
    rows = {k: [] for k in ("t", "phase", "x", "vdot", "tau")}
    f_heel, f_toe = np.zeros((n_support + n_flight, 3)), np.zeros((n_support + n_flight, 3))
    # support: standing still, weight shared by heel and toe so that no moment acts on the CoM
    set_posture(plant, ctx, REFERENCE_POSTURE)
    set_posture(plant, ctx, REFERENCE_POSTURE, base=(0.0, -lowest_contact_height(plant, ctx), 0.0))
    frames = contact_frames(plant)
    x_c = plant.CalcCenterOfMassPositionInWorld(ctx)[0]
    x_h, x_t = (frames[p].CalcPoseInWorld(ctx).translation()[0] for p in ("heel", "toe"))
    fz_toe = mass * G * (x_c - x_h) / (x_t - x_h)
    f_ext = {frames["heel"]: [0, 0, mass * G - fz_toe], frames["toe"]: [0, 0, fz_toe]}
    tau_support = _inverse_dynamics(plant, ctx, np.zeros(nq), f_ext)
    assert np.abs(tau_support[ib]).max() < 1e-9 * mass * G  # equilibrium of the free base
    x_stand = plant.GetPositionsAndVelocities(ctx).copy()
    for k in range(n_support):
        rows["t"].append(0.005 * k)
        rows["phase"].append(0)
        rows["x"].append(x_stand)
        rows["vdot"].append(np.zeros(nq))
        rows["tau"].append(tau_support[ih])
        f_heel[k], f_toe[k] = f_ext[frames["heel"]], f_ext[frames["toe"]]
    # flight: CoM on a parabola, constant pitch rate about the CoM, tuck held
    set_posture(plant, ctx, TUCK_POSTURE)
    r_B = plant.CalcCenterOfMassPositionInWorld(ctx)[[0, 2]]  # CoM from the base at theta = 0
    t0, c0 = 0.005 * n_support, np.array([0.0, 1.0])
    for tau_k in np.linspace(0.0, t_flight, n_flight):
        th = omega * tau_k
        R = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])  # about -y
        c = c0 + np.array([vx, vz]) * tau_k - [0.0, 0.5 * G * tau_k**2]
        v_c = np.array([vx, vz - G * tau_k])
        q, v, vdot = plant.GetPositions(ctx).copy(), np.zeros(nq), np.zeros(nq)
        q[ib], v[ib] = [*(c - R @ r_B), th], [*(v_c - omega * R @ [-r_B[1], r_B[0]]), omega]
        vdot[ib] = [*(np.array([0.0, -G]) + omega**2 * R @ r_B), 0.0]
        plant.SetPositionsAndVelocities(ctx, np.concatenate([q, v]))
        tau = _inverse_dynamics(plant, ctx, vdot)
        assert np.abs(tau[ib]).max() < 1e-8  # torque-free flight
        rows["t"].append(t0 + tau_k)
        rows["phase"].append(1)
        rows["x"].append(np.concatenate([q, v]))
        rows["vdot"].append(vdot)
        rows["tau"].append(tau[ih])
    x = np.array(rows["x"])
    kin = kinematic_series(plant, ctx, x)
    n = len(x)
    v_hinge = x[:, nq:][:, ih]
    tau = np.array(rows["tau"])
    forces = {p: np.zeros((n, 3)) for p in CONTACT_POINTS}
    forces["heel"], forces["toe"] = f_heel, f_toe
    return MotionRecord(
        t=np.array(rows["t"]),
        phase=np.array(rows["phase"]),
        q=x[:, :nq],
        v=x[:, nq:],
        vdot=np.array(rows["vdot"]),
        tau=tau,
        power=tau * v_hinge,
        p_WCcm=kin["p_WCcm"],
        v_WCcm=kin["v_WCcm"],
        H_back=kin["H_back"],
        q_names=plant.GetPositionNames(add_model_instance_prefix=False, always_add_suffix=False),
        tau_names=list(HINGES),
        contact_force=forces,
        p_WContact=kin["p_WContact"],
        residual_max=1e-9 * (1.0 + np.sin(np.arange(n))),
        grip_force=np.outer(np.sin(np.linspace(0, 3, n)), [120.0, 0.0, -80.0]),
    )


SUMMARY = {
    "rotations": np.float64(1.6),
    "n_samples": np.int64(240),
    "converged": np.bool_(True),
    "flight": {"H_back": np.array([1.0, 2.5]), "t_span": (0.2, 1.0), "dt": np.float32(0.5)},
    "notes": "synthetic",
}


@pytest.fixture(scope="module")
def record():
    return ballistic_record()


@pytest.fixture(scope="module")
def written(record, tmp_path_factory):
    out = tmp_path_factory.mktemp("res") / "run"
    return out, write_results(out, record, SUMMARY, figures=True, replay=True)


def test_fixture_is_physical(record):
    fl = record.phase_mask("flight")
    tau = record.t[fl] - record.t[fl][0]
    assert np.allclose(record.p_WCcm[fl][:, 2], 1.0 + 4.0 * tau - 0.5 * G * tau**2, atol=1e-9)
    assert np.allclose(record.v_WCcm[fl][:, 0], -0.3, atol=1e-9)
    assert record.H_back[fl].min() > 1.0 and np.ptp(record.H_back[fl]) < 1e-9  # backward, kept
    assert np.allclose(record.H_back[~fl], 0.0, atol=1e-12)


def test_every_file_written(written):
    out, paths = written
    expected = {"motion.csv", "motion.npz", "kinematics.mot", "summary.json", "replay.html"}
    expected |= {f"figures/fig{k}.{e}" for k in (
        "3_contact_paths", "4_contact_forces", "5_contact_displacement", "6_stick_sequence",
        "7_angular_momentum", "8_com_velocity", "9_joint_torques", "10_joint_power",
        "11_grip_force",
    ) for e in ("png", "pdf")}  # fmt: skip
    assert set(paths) == expected
    assert all(p.is_file() and p.stat().st_size > 150 and p.parent.is_relative_to(out)
               for p in paths.values())  # fmt: skip
    assert sorted(q.name for q in out.parent.iterdir()) == ["run"]  # no temporary left


def test_csv_parses_with_units(written, record):
    out, _ = written
    with open(out / "motion.csv", newline="") as f:
        rows = list(csv.reader(f))
    header, n = rows[0], len(record)
    assert len(rows) == n + 1 and {len(r) for r in rows} == {111}
    for col in (
        "t [s]",
        "q_knee [rad]",
        "q_base_x [m]",
        "q_base_y [m]",
        "q_base_qz [rad]",
        "v_base_x [m/s]",
        "vdot_knee [rad/s^2]",
        "tau_knee [N*m]",
        "power_hip [W]",
        "H_back [kg*m^2/s]",
        "f_heel_z [N]",
        "p_Wtoe_x [m]",
        "residual_max [rad|m]",
        "grip_force_z [N]",
    ):
        assert col in header, col  # fmt: skip
    assert {r[1] for r in rows[1:]} == set(PHASES)
    data = np.genfromtxt(out / "motion.csv", delimiter=",", skip_header=1, dtype=float)
    phase = np.genfromtxt(out / "motion.csv", delimiter=",", skip_header=1, dtype=str, usecols=1)
    assert data.shape == (n, 111) and np.isnan(data[:, 1]).all()
    assert list(phase) == [PHASES[c] for c in record.phase]
    assert np.array_equal(
        data[:, header.index("q_knee [rad]")], record.q[:, record.q_names.index("knee")]
    )
    assert np.array_equal(data[:, header.index("f_toe_z [N]")], record.contact_force["toe"][:, 2])


def test_npz_keys_shapes_and_round_trip(written, record):
    out, _ = written
    n = len(record)
    with np.load(out / "motion.npz", allow_pickle=False) as z:
        shapes = {k: z[k].shape for k in z.files}
        assert list(z["phase"][:1]) == ["support"] and z["q_names"][8] == "knee"
    assert shapes["t"] == (n,) and shapes["phase"] == (n,)
    assert shapes["q"] == shapes["v"] == shapes["vdot"] == (n, 16)
    assert shapes["tau"] == shapes["power"] == (n, 13)
    assert shapes["contact_force"] == shapes["p_WContact"] == (n, 4, 3)
    assert shapes["grip_force"] == (n, 3)
    back, summary = read_results(out)
    names = ("t", "phase", "q", "v", "vdot", "tau", "power", "p_WCcm", "v_WCcm", "H_back")
    for name in names + ("grip_force",):
        assert np.array_equal(getattr(back, name), getattr(record, name)), name
    assert back.q_names == record.q_names and back.tau_names == record.tau_names
    assert summary["flight"]["H_back"] == [1.0, 2.5]


def test_csv_and_npz_agree(written):
    out, _ = written
    a, _ = read_results(out, source="npz")
    b, _ = read_results(out, source="csv")
    for name in ("t", "phase") + SERIES + ("grip_force",):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name  # 17 digits: exact
    for p in CONTACT_POINTS:
        assert np.array_equal(a.contact_force[p], b.contact_force[p])
        assert np.array_equal(a.p_WContact[p], b.p_WContact[p])
    assert a.q_names == b.q_names and a.tau_names == b.tau_names
    _, units, _ = read_csv(out / "motion.csv")
    assert units["q_knee"] == "rad" and units["p_WCcm_z"] == "m"


def test_mot_is_opensim_storage(written, record):
    out, _ = written
    lines = (out / "kinematics.mot").read_text().splitlines()
    end = lines.index("endheader")
    header = dict(line.split("=", 1) for line in lines[1:end] if "=" in line)
    assert header == {"version": "1", "nRows": str(len(record)), "nColumns": "17",
                      "inDegrees": "yes"}  # fmt: skip
    labels = lines[end + 1].split("\t")
    assert labels[0] == "time" and labels[1:] == record.q_names
    table = np.array([[float(c) for c in line.split("\t")] for line in lines[end + 2 :]])
    assert table.shape == (len(record), 17)
    assert np.allclose(table[:, 0], record.t, rtol=1e-9, atol=1e-12)
    knee, pitch = labels.index("knee"), labels.index("base_qz")
    assert np.allclose(
        table[:, knee], np.degrees(record.q[:, record.q_names.index("knee")]), rtol=1e-8
    )
    assert np.allclose(table[:, pitch], np.degrees(record.q[:, 2]), rtol=1e-8, atol=1e-8)
    assert np.allclose(table[:, labels.index("base_y")], record.q[:, 1], rtol=1e-8)  # metres


def test_summary_json_converts_numpy(written):
    out, _ = written
    data = json.loads((out / "summary.json").read_text())
    assert data == {"rotations": 1.6, "n_samples": 240, "converged": True, "notes": "synthetic",
                    "flight": {"H_back": [1.0, 2.5], "t_span": [0.2, 1.0], "dt": 0.5}}  # fmt: skip
    assert type(data["n_samples"]) is int and type(data["converged"]) is bool


def _no_output(parent, name="run"):
    return not (parent / name).exists() and not any(parent.glob(f".{name}*"))


def test_nan_in_record_refused(record, tmp_path):
    bad = ballistic_record(n_support=3, n_flight=5)
    bad.tau[4, 2] = np.nan
    with pytest.raises(ValueError, match="'tau' holds NaN"):
        write_results(tmp_path / "run", bad, {}, figures=False, replay=False)
    assert _no_output(tmp_path)


def test_nan_in_summary_refused(record, tmp_path):
    summary = {"flight": {"H": np.array([1.0, np.inf])}, "ok": 1.0}
    with pytest.raises(ValueError, match=r"summary\['flight'\]\['H'\]\[1\] is inf"):
        write_results(tmp_path / "run", record, summary, figures=False, replay=False)
    with pytest.raises(ValueError, match=r"summary\['x'\] is nan"):
        write_results(tmp_path / "run", record, {"x": float("nan")}, figures=False, replay=False)
    assert _no_output(tmp_path)


def test_failing_write_leaves_nothing_and_keeps_old(record, tmp_path, monkeypatch):
    out = tmp_path / "run"
    write_results(out, record, {"version": 1}, figures=False, replay=False)

    def disk_full(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(results, "write_mot", disk_full)
    with pytest.raises(OSError, match="disk full"):
        write_results(out, record, {"version": 2}, figures=False, replay=False)
    with pytest.raises(OSError, match="disk full"):
        write_results(tmp_path / "fresh", record, {}, figures=False, replay=False)
    assert _no_output(tmp_path, "fresh")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]
    assert json.loads((out / "summary.json").read_text()) == {"version": 1}  # old one intact
    assert sorted(p.name for p in out.iterdir()) == [
        "kinematics.mot", "motion.csv", "motion.npz", "summary.json"
    ]  # fmt: skip


def test_existing_folder_replaced(record, tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "stale.txt").write_text("old")
    paths = write_results(out, record, {"version": 3}, figures=False, replay=False)
    assert sorted(paths) == ["kinematics.mot", "motion.csv", "motion.npz", "summary.json"]
    assert not (out / "stale.txt").exists() and sorted(p.name for p in tmp_path.iterdir()) == [
        "run"
    ]


def test_staged_dir_writes_whole_or_not_at_all(tmp_path):
    """The one home of atomic folders: a clean exit replaces the old folder; an error leaves
    the old folder as it was and no staging folder beside it; a file in the way is refused."""
    out = tmp_path / "study"
    out.mkdir()
    (out / "old.txt").write_text("old")
    with pytest.raises(RuntimeError, match="midway"):
        with results.staged_dir(out) as stage:
            assert stage.parent == tmp_path and stage != out and not any(stage.iterdir())
            (stage / "new.txt").write_text("new")
            raise RuntimeError("midway")
    assert [p.name for p in tmp_path.iterdir()] == ["study"]
    assert [p.name for p in out.iterdir()] == ["old.txt"]
    with results.staged_dir(out) as stage:
        (stage / "new.txt").write_text("new")
        assert [p.name for p in out.iterdir()] == ["old.txt"]  # untouched until the end
    assert [p.name for p in tmp_path.iterdir()] == ["study"]
    assert [p.name for p in out.iterdir()] == ["new.txt"] and (out.stat().st_mode & 0o777) == 0o755
    (tmp_path / "afile").write_text("x")
    with pytest.raises(ValueError, match="afile is a file; give a folder path"):
        with results.staged_dir(tmp_path / "afile"):
            pass


def test_bad_arguments(record, tmp_path):
    (tmp_path / "afile").write_text("x")
    with pytest.raises(ValueError, match="is a file"):
        write_results(tmp_path / "afile", record, {}, figures=False, replay=False)
    with pytest.raises(ValueError, match="source must be"):
        read_results(tmp_path, source="xls")
    with pytest.raises(ValueError, match="type object"):
        results.summary_json({"f": object()})
    assert coordinate_unit("base_x") == coordinate_unit("base_y") == "m"
    assert coordinate_unit("base_qz") == coordinate_unit("knee") == "rad"


def test_figure_helpers(record, tmp_path):
    assert phase_boundaries(record) == [(record.t[40], "flight")]
    frames = stick_frames(record)
    fl = frames[frames >= 40]
    # 0.8 s at 1 turn/s: a frame every 1/8 turn -> 0, 1/8, ..., 6/8 turn, plus the last sample
    assert len(fl) == 8 and fl[-1] == len(record) - 1
    assert np.allclose(np.diff(record.q[fl[:-1], 2]), np.pi / 4, atol=2 * np.pi * 0.8 / 199)
    assert (frames < 40).sum() == 6
    bad = ballistic_record(n_support=2, n_flight=3)
    bad.tau_names = [n if n != "knee" else "knie" for n in bad.tau_names]
    with pytest.raises(ValueError, match=r"\['knee'\] not in record.tau_names"):
        make_figures(tmp_path, bad)


def test_joint_torque_figure_draws_each_published_range_as_a_band(record):
    from drakesynth.model.torque_limits import JOINT_MAXIMA
    from drakesynth.outputs.figures import fig_joint_torques

    fig = fig_joint_torques(record)
    names = [n for n in record.tau_names if n in JOINT_MAXIMA]
    assert len(names) == 9 and len(fig.axes) == len(names)
    for ax, name in zip(fig.axes, names, strict=True):
        assert ax.get_ylabel().startswith(name)
        (band,) = ax.patches
        y = band.get_path().transformed(band.get_patch_transform()).vertices[:, 1]
        lo, hi = JOINT_MAXIMA[name].bounds
        # the band's data-space extent is the published range (axhspan: y in data units)
        assert (y.min(), y.max()) == pytest.approx((lo, hi))


def test_an_npz_written_before_the_grip_reads_with_zero_grip(written, tmp_path):
    out, _ = written
    with np.load(out / "motion.npz", allow_pickle=False) as z:
        old = {k: z[k] for k in z.files if k != "grip_force"}
    folder = tmp_path / "old"
    folder.mkdir()
    np.savez_compressed(folder / "motion.npz", **old)
    (folder / "summary.json").write_text((out / "summary.json").read_text())
    back, _ = read_results(folder)
    assert back.grip_force.shape == (len(back), 3) and not back.grip_force.any()
