"""``convert`` settles the input's convention like any other fact (issue 28.4): from the file's own Euler
columns beside its quaternion or matrix, else a refusal naming ``--from-frame``, never an assumed NED.

Expected values: the frame each input was written in (``orient --frame F`` by the command line, or SciPy
``Rotation`` for a SciPy-style file), and SciPy called directly for the angles of a refused file.
"""

from __future__ import annotations

import csv

import numpy as np
import pytest
from logtools import run_cli
from scipy.spatial.transform import Rotation

from sensorframes.cli import commands

SAMPLE = commands.sample_path()


def table(path) -> dict[str, np.ndarray]:
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    return {n: np.array([float(r[k]) for r in rows[1:]]) for k, n in enumerate(rows[0]) if n != "valid"}


@pytest.mark.parametrize("frame", ["ned", "android", "win8"])
def test_an_orient_output_says_its_own_frame(tmp_path, capsys, frame):
    oriented = tmp_path / f"{frame}.csv"
    assert run_cli(["orient", SAMPLE, "--frame", frame, "-o", oriented, "-q"], capsys)[0] == 0
    told, given = tmp_path / "told.csv", tmp_path / "given.csv"
    code, _, err = run_cli(["convert", oriented, "--to-frame", "ned", "--to-repr", "quaternion", "-o", told], capsys)
    assert code == 0, err
    assert f"input convention {frame}: its roll, pitch, yaw agree with its quaternion in {frame}" in err
    assert run_cli(["convert", oriented, "--from-frame", frame, "--to-frame", "ned", "--to-repr", "quaternion",
                    "-o", given, "-q"], capsys)[0] == 0
    assert told.read_bytes() == given.read_bytes()


def test_a_quaternion_without_its_angles_is_refused_naming_from_frame(tmp_path, capsys):
    path = tmp_path / "q.csv"
    q = Rotation.from_euler("z", [[10], [20], [30]], degrees=True).as_quat(scalar_first=True)
    np.savetxt(path, q, delimiter=",", header="q0,q1,q2,q3", comments="")
    code, _, err = run_cli(["convert", path, "-o", tmp_path / "o.csv"], capsys)
    assert code == 1 and not (tmp_path / "o.csv").exists()
    assert "--from-frame ned|android|win8|android-sm|windows|scipy" in err
    assert "no roll, pitch, yaw" in err


def test_a_file_whose_angles_match_no_frame_is_refused(tmp_path, capsys):
    """Sensor Logger's Orientation.csv: a quaternion (qx, qy, qz, qw) beside roll, pitch, yaw in radians of
    another convention: no frame's Euler sequence reproduces it, so nothing is assumed."""
    rot = Rotation.from_euler("ZXY", np.random.default_rng(3).uniform(-1, 1, size=(40, 3)))
    xyzw = rot.as_quat()
    angles = rot.as_euler("ZXY")  # radians, another sequence
    path = tmp_path / "Orientation.csv"
    rows = np.column_stack([xyzw[:, 2], xyzw[:, 1], xyzw[:, 0], xyzw[:, 3], angles[:, 1], angles[:, 2], angles[:, 0]])
    np.savetxt(path, rows, delimiter=",", header="qz,qy,qx,qw,roll,pitch,yaw", comments="", fmt="%.9f")
    code, _, err = run_cli(["convert", path, "-o", tmp_path / "o.csv"], capsys)
    assert code == 1 and "agree with its quaternion in none of the frames" in err and "--from-frame" in err


def test_a_file_of_angles_alone_is_refused(tmp_path, capsys):
    path = tmp_path / "e.csv"
    path.write_text("roll,pitch,yaw\n1,2,3\n4,5,6\n")
    code, _, err = run_cli(["convert", path, "--to-frame", "android", "-o", tmp_path / "o.csv"], capsys)
    assert code == 1 and "Euler angles alone do not say their frame" in err


def test_from_frame_android_sm_alone_says_to_frame_would_help(tmp_path, capsys):
    path = tmp_path / "q.csv"
    path.write_text("q0,q1,q2,q3\n1,0,0,0\n")
    code, _, err = run_cli(["convert", path, "--from-frame", "android-sm", "-o", tmp_path / "o.csv"], capsys)
    assert code == 2 and "give --to-frame ned|android|win8" in err and "--to-repr quaternion|matrix" in err


def test_the_evidence_is_read_against_scipy_angles(tmp_path, capsys):
    """A NED quaternion beside SciPy's own NED angles (yaw, pitch, roll about z, y', x'': the note's aerospace
    sequence) is told as NED; the converted Android angles match SciPy's for the same rotation."""
    rng = np.random.default_rng(7)
    ypr = np.column_stack([rng.uniform(-170, 170, 30), rng.uniform(-80, 80, 30), rng.uniform(-170, 170, 30)])
    body_to_ned = Rotation.from_euler("ZYX", ypr, degrees=True)
    q = body_to_ned.as_quat(scalar_first=True)  # the project's NED quaternion: the same numbers
    q[q[:, 0] < 0] *= -1
    path = tmp_path / "ned.csv"
    rows = np.column_stack([q, ypr[:, 2], ypr[:, 1], ypr[:, 0]])
    np.savetxt(path, rows, delimiter=",", header="q0,q1,q2,q3,roll,pitch,yaw", comments="", fmt="%.12f")
    code, _, err = run_cli(["convert", path, "--to-repr", "quaternion", "--to-frame", "scipy", "-o",
                            tmp_path / "o.csv"], capsys)
    assert code == 0 and "input convention ned" in err, err
    out = table(tmp_path / "o.csv")
    got = Rotation.from_quat(np.column_stack([out[c] for c in ("qx", "qy", "qz", "qw")]))
    assert np.degrees((got.inv() * body_to_ned).magnitude()).max() < 1e-6
