"""Files of a synthesised motion: ``motion.csv``, ``motion.npz``, ``kinematics.mot``,
``summary.json`` and optionally figures and a Meshcat replay, written atomically.

Owns no equation of METHOD.md: it stores the series of its "Outputs" paragraph (the paper's
Figs. 3-9) so that the dynamics can be recomputed with Drake and the model file (q, v, vdot in
plant order with ``q_names``; tau in actuator order with ``tau_names``).

``motion.csv`` is plain text: ONE header line of column names ``quantity [unit]``
(e.g. ``q_knee [rad]``, ``f_heel_z [N]``), then one row per sample, comma separated; the column
``phase`` holds text (``support`` or ``flight``), every other column a float written with 17
significant digits (``nan`` where a contact point's position is unknown). Read it with
``csv.reader`` (no numpy), or with numpy::

    names = open(path).readline().strip().split(",")
    data = numpy.genfromtxt(path, delimiter=",", skip_header=1, dtype=float)  # phase -> nan
    phase = numpy.genfromtxt(path, delimiter=",", skip_header=1, dtype=str, usecols=1)

``kinematics.mot`` is an OpenSim Storage file (angles in degrees, translations in metres).
With Drake's planar-joint names, ``base_x`` is world x, ``base_y`` is world z (up) and
``base_qz`` the pitch theta about world -y (backward positive).
"""

from __future__ import annotations

import os
import shutil
import tempfile
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from drakesynth.outputs.record import MotionRecord
from drakesynth.outputs.results_files import (  # re-exported
    check_names,
    coordinate_unit,
    summary_json,
    write_csv,
    write_mot,
    write_npz,
)
from drakesynth.outputs.results_read import read_csv, read_results  # re-exported

__all__ = [
    "coordinate_unit",
    "write_csv",
    "write_npz",
    "write_mot",
    "summary_json",
    "replace_dir",
    "staged_dir",
    "write_results",
    "read_csv",
    "read_results",
]


def replace_dir(tmp: Path, out_dir: Path) -> None:
    """Moves the finished ``tmp`` onto ``out_dir`` (an old ``out_dir`` survives any failure)."""
    old = None
    if out_dir.exists():
        old = out_dir.with_name(f".{out_dir.name}.old-{uuid.uuid4().hex[:8]}")
        os.rename(out_dir, old)
    try:
        os.rename(tmp, out_dir)
    except BaseException:
        if old is not None:
            os.rename(old, out_dir)
        raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


@contextmanager
def staged_dir(out_dir) -> Iterator[Path]:
    """Yields a new, empty sibling folder of ``out_dir`` to write into. On a clean exit the
    sibling replaces ``out_dir`` (:func:`replace_dir`); on any error it is removed and an
    existing ``out_dir`` is kept, so a folder of results is written whole or not at all."""
    out_dir = Path(out_dir).absolute()
    if out_dir.exists() and not out_dir.is_dir():
        raise ValueError(f"out_dir {out_dir} is a file; give a folder path")
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.", suffix=".tmp", dir=out_dir.parent))
    try:
        os.chmod(tmp, 0o755)  # mkdtemp makes it private
        yield tmp
        replace_dir(tmp, out_dir)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def write_results(
    out_dir,
    record: MotionRecord,
    summary: dict,
    figures: bool = True,
    replay: bool = True,
    progress=None,
    workers: int | None = None,
) -> dict[str, Path]:
    """Writes every file into a temporary sibling of ``out_dir``, then renames it into place.

    The figures are drawn in ``workers`` forked processes (default: up to 2, one per core)
    while this process writes the data files and records the replay. Returns {file name
    relative to out_dir: final path}. On any error (NaN/inf in the record or the summary, a
    failing writer) no partial folder is left and an existing ``out_dir`` is kept.
    ``progress(text)`` is told each step.
    """
    say = progress or (lambda text: None)
    workers = min(2, os.cpu_count() or 1) if workers is None else workers
    out_dir = Path(out_dir).absolute()
    record.check_finite()
    check_names(record)
    text = summary_json(summary)
    with staged_dir(out_dir) as tmp:
        if figures:  # drawn in the workers while this process writes the other files
            from drakesynth.outputs.figures import FIGURES, render_figures

            say(f"drawing {len(FIGURES)} figures (PNG and PDF) in {workers} process(es) ...")
            wait_for_figures = render_figures(tmp / "figures", record, workers=workers)
        written = []
        try:
            say("writing motion.csv, motion.npz, kinematics.mot, summary.json ...")
            written += [
                write_csv(tmp / "motion.csv", record),
                write_npz(tmp / "motion.npz", record),
                write_mot(tmp / "kinematics.mot", record),
            ]
            (tmp / "summary.json").write_text(text)
            written.append(tmp / "summary.json")
            if replay:
                from drakesynth.outputs.replay import save_replay_html

                say("recording the Meshcat replay (replay.html) ...")
                written.append(save_replay_html(tmp / "replay.html", record))
        finally:  # the figure workers finish (or fail) before anything else happens
            if figures:
                written += wait_for_figures()
        names = [p.relative_to(tmp).as_posix() for p in written]
    return {n: out_dir / n for n in names}
