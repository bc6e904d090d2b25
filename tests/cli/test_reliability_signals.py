"""Issue 22, interrupts and the exit: a signal while the package imports, inside a finalizer, and the
exit under load; and ``--on-error skip`` reading a few bad rows without re-parsing whole blocks.
Item numbers are issue 22's.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.csv as pacsv
import pytest
from logtools import run_cli
from test_reliability_outputs import CAL_FLAGS, ORIENT_FLAGS, sphere_log

from sensorframes.cli import interrupts, run
from sensorframes.readers import read

SRC = str(Path(__file__).resolve().parents[2] / "src")


def env() -> dict:
    return dict(os.environ, PYTHONPATH=SRC + os.pathsep + os.environ.get("PYTHONPATH", ""))


# -- 13: a signal while the package imports ---------------------------------------------------------------------


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_while_the_package_imports_is_one_line(sig, code):
    # the entry point arms its handlers before `import sensorframes`; the signal lands in that import
    script = (f"import sensorframes_cli, os, signal; os.kill(os.getpid(), signal.{sig.name}); "
              "import sensorframes.cli.main; sensorframes_cli.main()")
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env(), timeout=120,
                          preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    assert proc.returncode == code, proc.stderr
    assert proc.stderr.strip() == f"sensorframes: {'interrupted' if code == 130 else 'terminated'}; no output written"


def test_ctrl_c_in_the_first_moments_never_shows_our_traceback(tmp_path):
    """SIGINT at several moments of the start: a traceback may only come from Python's own start-up
    (before the entry point's first line), never from inside the package."""
    launcher = [sys.executable, "-c", "import sensorframes_cli; sensorframes_cli.main()", "orient", "-q", "-o",
                str(tmp_path / "o.csv"), "--overwrite", "--method", "ecompass"]
    for delay in (0.05, 0.2, 0.4, 0.8):
        proc = subprocess.Popen(launcher, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env(),
                                preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
        time.sleep(delay)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=120)
        text = err.decode()
        if "Traceback" in text:
            assert "sensorframes" not in text.split("Traceback", 1)[1], text
        else:
            assert proc.returncode in (0, 130, -signal.SIGINT), text
            assert len(text.strip().splitlines()) <= 1, text


LATE_IMPORTS = """
import sys
late = []
class Hook:
    def find_spec(self, name, path=None, target=None):
        state = sys.modules.get("sensorframes.cli.interrupts")
        if state is not None and state.STATE["armed"] and name not in sys.modules:
            late.append(name)
sys.meta_path.insert(0, Hook())
from sensorframes.cli.main import main
code = main(sys.argv[1:])
print(code, sorted(set(late)))
"""


@pytest.mark.parametrize("command", ["orient", "plot"])
def test_nothing_is_imported_once_the_handlers_raise(tmp_path, command):
    """An interrupt inside an import leaves its file open and the import half done (pandas, which pyarrow's
    first scalar imports, took 0.3-1 s of every run): everything is imported before the handlers are armed."""
    log = sphere_log(tmp_path / "log.csv", n=2000)
    args = ["orient", str(log), "-q", "-o", str(tmp_path / "o.parquet"), *ORIENT_FLAGS, "--accel-units", "g",
            "--mag-units", "uT"]
    if command == "plot":
        subprocess.run([sys.executable, "-m", "sensorframes.cli", *args], env=env(), check=True, timeout=120)
        args = ["plot", str(tmp_path / "o.parquet"), "-o", str(tmp_path / "o.png")]
    proc = subprocess.run([sys.executable, "-c", LATE_IMPORTS, *args], capture_output=True, text=True, env=env(),
                          timeout=120)
    assert proc.stdout.strip().splitlines()[-1] == "0 []", (proc.stdout, proc.stderr)  # plot prints its PNG first


# -- 13: a signal that lands in a finalizer -----------------------------------------------------------------------


class _Interrupts:
    """An object whose finalizer receives SIGINT (as when Ctrl-C lands while the collector runs)."""

    def __del__(self):
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.01)  # the handler runs here, inside the finalizer


def test_a_signal_inside_a_finalizer_is_not_lost_nor_printed(tmp_path, capsys, monkeypatch):
    to_table = run.to_table

    def dropping(out):
        _Interrupts()  # made and dropped at once: its finalizer runs now
        return to_table(out)

    monkeypatch.setattr(run, "to_table", dropping)
    code, _, err = run_cli(["orient", "-o", tmp_path / "o.csv", "--method", "ecompass", "--threads", "1"], capsys)
    assert code == 130, err
    assert err.strip() == "sensorframes orient: interrupted; no output written", err
    assert not (tmp_path / "o.csv").exists()
    assert interrupts.STATE["armed"] is False


def test_a_signal_inside_a_finalizer_at_the_very_end_is_reported(tmp_path, capsys, monkeypatch):
    from sensorframes.cli import inspect_report

    to_text = inspect_report.to_text

    def dropping(*a, **kw):
        text = to_text(*a, **kw)
        _Interrupts()
        return text

    monkeypatch.setattr(inspect_report, "to_text", dropping)
    code, out, err = run_cli(["inspect"], capsys)
    assert code == 130, err
    assert err.strip() == "sensorframes inspect: interrupted as the run ended; its output was complete", err
    assert "Exception ignored" not in err


# -- 22: the exit under load ------------------------------------------------------------------------------------


TEARDOWN = "import atexit, os\natexit.register(lambda: os.write(2, b'TEARDOWN RAN'))\n"
"""Registered first in a child: printed only if the interpreter's teardown (where Arrow's pool races) runs."""


@pytest.mark.parametrize("start", ["import sensorframes_cli\nsensorframes_cli.main()",
                                   "import runpy\nrunpy.run_module('sensorframes.cli', run_name='__main__')"],
                         ids=["console-script", "python-m"])
def test_the_command_ends_without_the_interpreters_teardown(tmp_path, start):
    log = sphere_log(tmp_path / "log.csv", n=2000)
    out = tmp_path / "cal.json"
    proc = subprocess.run([sys.executable, "-c", TEARDOWN + start, "calibrate", str(log), "-q", "-o", str(out),
                           *CAL_FLAGS], capture_output=True, text=True, env=env(), timeout=120)
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr  # no TEARDOWN RAN: static destructors skipped
    assert json.loads(out.read_text())["units"] == "uT"  # and the output was complete before the end


def test_a_system_exit_from_the_run_also_ends_without_the_teardown(tmp_path):
    script = TEARDOWN + ("import sys, sensorframes_cli, sensorframes.cli.main\n"
                         "def run():\n    raise SystemExit(3)\n"
                         "sys.modules['sensorframes.cli.main'].main = run\nsensorframes_cli.main()")
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env(), timeout=120)
    assert (proc.returncode, proc.stderr) == (3, "")


def test_calibrate_exits_cleanly_under_load(tmp_path):
    """Four calibrate runs at once on the machine's cores (each a load for the others), all exiting while
    Arrow's pool may still hold threads: every one exits 0 with its output whole (no abort, exit 134)."""
    log = sphere_log(tmp_path / "log.csv", n=5000)
    procs = [subprocess.Popen([sys.executable, "-m", "sensorframes.cli", "calibrate", str(log), "-q", "-o",
                               str(tmp_path / f"cal{k}.json"), *CAL_FLAGS], stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True, env=env()) for k in range(4)]
    results = [(p.wait(timeout=180), p.communicate()[1]) for p in procs]
    assert results == [(0, "")] * 4, results
    fits = [json.loads((tmp_path / f"cal{k}.json").read_text()) for k in range(4)]
    assert all(f == fits[0] for f in fits)


# -- 20: --on-error skip re-parses only short pieces ------------------------------------------------------------


def test_skip_scans_only_short_pieces_and_keeps_every_good_row(tmp_path, capsys, monkeypatch):
    n = 20_000
    rng = np.random.default_rng(1)
    good = rng.normal(size=(n, 6)).round(6)
    good[:, 2] += 1.0
    lines = [",".join(repr(float(v)) for v in row) for row in good]
    bad_at = (17, 9000, 19_999)
    for k in bad_at:
        lines[k] = "1,2,x,4,5,6"
    path = tmp_path / "log.csv"
    path.write_text("ax,ay,az,mx,my,mz\n" + "\n".join(lines) + "\n")
    scanned = []
    scan = read.Reader._scan_block

    def counting(self, block, *a, **kw):
        scanned.append(block.count(b"\n"))
        return scan(self, block, *a, **kw)

    monkeypatch.setattr(read.Reader, "_scan_block", counting)
    out = tmp_path / "o.csv"
    code, _, err = run_cli(["orient", path, "-q", "-o", out, "--on-error", "skip", *ORIENT_FLAGS, "--accel-units",
                            "g"], capsys)
    assert code == 0, err
    assert sum(scanned) <= 2 * len(bad_at) * read.SCAN_LINES, scanned  # the sample's pass and the run's
    clean = tmp_path / "clean.csv"
    keep = [k for k in range(n) if k not in bad_at]
    clean.write_text("ax,ay,az,mx,my,mz\n" + "\n".join(lines[k] for k in keep) + "\n")
    code, _, err = run_cli(["orient", clean, "-q", "-o", tmp_path / "c.csv", *ORIENT_FLAGS, "--accel-units", "g"],
                           capsys)
    assert code == 0, err
    assert pacsv.read_csv(out).equals(pacsv.read_csv(tmp_path / "c.csv"))
    report = (tmp_path / "o.csv.errors.csv").read_text().splitlines()
    assert [int(r.split(",")[1]) for r in report[1:]] == [k + 2 for k in bad_at]
