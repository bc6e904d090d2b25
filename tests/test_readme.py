"""Every code block of the README runs as shown, and prints what the README says it prints.

- ``python`` blocks run in order in one namespace; what each prints is compared with the ``text``
  block right after it (a block without one must print nothing).
- ``console`` blocks run in one empty folder: ``$ sensorframes ...`` in-process through
  ``sensorframes.cli.main`` (exit code 0; its stdout then its stderr against the lines under the
  command), any other ``$`` line through the shell. Only the ``elapsed:`` timing line is compared
  by its form instead of its numbers.
- the ``sh`` set-up block cannot install anything here: its extras must exist in pyproject.toml,
  its second line must be the command CI runs (``.ci/run``), and its ``sensorframes orient`` must run.
"""

from __future__ import annotations

import contextlib
import io
import re
import shlex
import subprocess
from pathlib import Path

import numpy as np
import pytest

from sensorframes import cli

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
TIMING = re.compile(r"  elapsed: +\d+(\.\d+)? s \([\d,]+ rows/s\)")


def blocks() -> list[tuple[str, str]]:
    """(language, text) of every fenced block, in order."""
    text = README.read_text(encoding="utf-8")
    return [(m.group(1), m.group(2)) for m in re.finditer(r"^```(\w*)\n(.*?)^```\s*$", text, re.S | re.M)]


def python_with_output() -> list[tuple[str, str | None]]:
    """Each python block with the text block right after it (None if the next block is not text)."""
    bs = blocks()
    out = []
    for n, (lang, code) in enumerate(bs):
        if lang == "python":
            nxt = bs[n + 1] if n + 1 < len(bs) else ("", "")
            out.append((code, nxt[1] if nxt[0] == "text" else None))
    return out


@pytest.fixture(scope="module")
def tour():
    """The namespace after running every python block, and what each printed."""
    scope: dict = {}
    printed = []
    for code, _ in python_with_output():
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            exec(compile(code, "README.md", "exec"), scope)  # the project's own README, not user input
        printed.append(buf.getvalue())
    return scope, printed


def test_every_python_block_prints_what_the_readme_shows(tour):
    _, printed = tour
    pairs = python_with_output()
    assert len(pairs) >= 3
    for (code, expected), got in zip(pairs, printed):
        assert got == (expected or ""), code


def azimuth_difference(R) -> np.ndarray:
    """|legacy - getOrientation azimuth| (degrees) of Android global->sensor matrices, written out here.

    Legacy (the note, section 3): the compass is the yaw of the frame's Euler angles. getOrientation:
    atan2 of elements (0, 1) and (1, 1) of the device->world matrix, i.e. (1, 0) and (1, 1) of R.
    """
    import sensorframes as sf

    legacy = sf.ANDROID.angles(R).compass
    modern = np.degrees(np.arctan2(R[..., 1, 0], R[..., 1, 1]))
    return np.abs((legacy - modern + 180.0) % 360.0 - 180.0)


def android_matrices(path) -> np.ndarray:
    """eCompass of an x-io log relabelled by hand to a phone's ENU axes: (x, y, z) = (-y, x, z) of NWU."""
    import sensorframes as sf

    d = np.loadtxt(path, delimiter=",", skiprows=1)
    (ax, ay, az), (mx, my, mz) = d[:, 4:7].T, d[:, 7:10].T
    return sf.ANDROID.ecompass(np.stack([-ay, ax, az], -1), np.stack([-my, mx, mz], -1))[0]


def test_python_tour_results_are_true(tour):
    _, printed = tour
    text = "".join(printed)
    # flat x-io unit (NWU): the field leans 0.4 uT west of the x axis, so x points that far east of
    # magnetic north; the field dips below the horizon by atan(41.1 / |horizontal|)
    heading = np.degrees(np.arctan2(0.4, 15.3))
    dip = np.degrees(np.arctan2(41.1, np.hypot(15.3, 0.4)))
    assert f"compass {heading:.2f} deg from magnetic north, inclination {dip:.1f} deg\n" in text
    # the bundled sample's azimuth difference, computed here without the tour's conversions
    sample = ROOT / "src" / "sensorframes" / "data" / "xio_sample.csv"
    assert f"azimuths differ by up to {azimuth_difference(android_matrices(sample)).max():.1f} deg\n" in text


def test_readme_azimuth_difference_on_the_recording(record_property):
    """The README's 34.9 degrees on the full recording; on the excerpt (a plain clone) at most that."""
    from conftest import xio_recording

    rec = xio_recording()
    record_property("data", rec.label)
    worst = azimuth_difference(android_matrices(rec.path)).max()
    assert "34.9 on the whole 13,514-row x-io recording" in README.read_text(encoding="utf-8")
    if rec.step == 1:
        assert round(worst, 1) == 34.9, rec.label
    else:  # every 20th row of the same recording: not more than the whole, still well over 1 degree
        assert 1.0 < worst <= 34.9, (rec.label, worst)


def console_commands() -> list[tuple[str, list[str]]]:
    """(command, expected output lines) of every console block, in order."""
    out = []
    for lang, text in blocks():
        if lang != "console":
            continue
        for line in text.splitlines():
            if line.startswith("$ "):
                out.append((line[2:], []))
            else:
                out[-1][1].append(line)
    return out


def run_command(command: str, capsys) -> tuple[int, list[str]]:
    args = shlex.split(command)
    if args[0] == "sensorframes":
        capsys.readouterr()
        code = cli.main(args[1:])
        out, err = capsys.readouterr()
        return code, (out + err).splitlines()
    with capsys.disabled():
        done = subprocess.run(command, shell=True, capture_output=True, text=True, check=False)
    return done.returncode, (done.stdout + done.stderr).splitlines()


def test_every_console_command_runs_and_prints_what_the_readme_shows(tmp_path, monkeypatch, capsys):
    # the README's commands run from the repository's root: its files are linked, its outputs land here
    for name in ("src", "tests"):
        (tmp_path / name).symlink_to(ROOT / name)
    monkeypatch.chdir(tmp_path)
    commands = console_commands()
    assert sum(c.startswith("sensorframes ") for c, _ in commands) >= 4
    for command, expected in commands:
        code, got = run_command(command, capsys)
        assert code == 0, (command, got)
        assert len(got) == len(expected), (command, got)
        for g, e in zip(got, expected):
            if TIMING.fullmatch(e):
                assert TIMING.fullmatch(g), (command, g)
            else:
                assert g == e, command
    assert (tmp_path / "sample_ned.png").read_bytes()[:4] == b"\x89PNG"
    for command, _ in commands:  # a second time, on their own outputs (a newcomer runs them again)
        code, got = run_command(command, capsys)
        assert code == 0, (command, got)
    written = sorted(p.name for p in tmp_path.iterdir() if p.name not in ("src", "tests"))
    assert len(written) >= 8
    if (ROOT / ".git").exists():  # what they write in the repository's root is ignored by git
        with capsys.disabled():
            ignored = subprocess.run(["git", "-C", str(ROOT), "check-ignore", "--no-index", *written],
                                     capture_output=True, text=True, check=False).stdout.split()
        assert sorted(ignored) == written


def test_setup_block_names_real_extras_and_the_ci_command(capsys):
    lang, text = blocks()[0]
    assert lang == "sh"
    lines = text.splitlines()
    assert len(lines) == 2
    pyproject = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    section = pyproject.split("[project.optional-dependencies]", 1)[1].split("\n[", 1)[0]
    for extra in re.findall(r'pip install (?:-e )?"\.\[(\w+)\]"', text):
        assert re.search(rf"^{extra} = \[", section, re.M), extra
    extras = re.findall(r'pip install (?:-e )?"\.\[(\w+)\]"', text)
    assert extras == ["cli", "test"]
    # the README's test command is what CI runs (which only adds --quiet to pip)
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8").strip().splitlines()[-1]
    assert ci.replace("pip install --quiet ", "pip install ") == lines[1]
    assert lines[0].endswith("&& sensorframes orient")
    assert cli.main(["orient"]) == 0
    out, err = capsys.readouterr()
    assert out.startswith("Time (s),") and "rows:            3000" in err


def test_readme_states_what_a_new_user_needs():
    text = README.read_text(encoding="utf-8")
    for fact in (
        "compass heading is from magnetic north",
        "x to the right of the screen, y to its top edge and z out of the",
        "`Sensor.TYPE_ORIENTATION`",
        "by 180 degrees when it lies face down",
        "sf.android.get_orientation",
        "`--accel X,Y,Z` (and `--mag X,Y,Z`",
        "`--mag-units uT|nT|mG|G`",
        "A log whose header the table does not know is refused",
        "The device's axes are never assumed",
        "### Logs it reads",
        "left-handed",
    ):
        assert fact in " ".join(text.split()) or fact in text, fact
