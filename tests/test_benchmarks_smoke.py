"""Smoke test of ``python -m benchmarks``: it runs at N = 1e3 and marks every target (no timings asserted)."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
STATUSES = {"met", "NOT met", "not available", "N too small"}
# every target of issue 5, by the start of its label
TARGETS = [
    "angles(R) ned >= 8x", "angles(R) android >= 8x", "angles(R) win8 >= 8x",
    "matrix(roll, pitch, yaw) ned >= 10x", "angles_from_quaternion(q) ned >= 1.5x",
    "quaternion_from_matrix(R) >= 4x", "angles(R) ned <= 3x one np.copy",
    "ecompass >= 20x", "angles(R) ned float32 >= 1.3x", "ecompass(accel, mag)",
    "one sample angles(R) ned >= 4x", "peak extra memory angles(R) ned <= 4x",
    "cli orient from CSV >= 300,000", "cli orient from CSV peak RSS", "cli orient from PARQUET >= 2,000,000",
    "cli orient from PARQUET peak RSS",
    # the real-log issues (fusion, filter, calibration, inspection)
    "fuse vqf <= 1.3x", "fuse vqf offline <= 1.3x", "lpf_orientation >= 200,000", "calibrate_magnetometer of 1e6",
    "inspect_arrays of 1e6", "cli orient --method vqf from CSV >= 250,000", "cli orient --method vqf from PARQUET",
]


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    if not (ROOT / "benchmarks" / "__main__.py").exists():
        pytest.skip("benchmarks/ not in this checkout")
    out = tmp_path_factory.mktemp("bench") / "bench.json"
    proc = subprocess.run(
        [sys.executable, "-m", "benchmarks", "--quick", "--repeats", "1", "--loop-cap", "20", "--json", str(out)],
        cwd=ROOT, capture_output=True, text=True, timeout=300,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc.stdout, json.loads(out.read_text())


def test_table_has_every_operation(run):
    stdout, data = run
    for op in ("angles(R)", "matrix(roll, pitch, yaw)", "angles_from_quaternion(q)", "quaternion_from_matrix(R)",
               "ecompass(accel, mag)", "angles(R) one 3x3"):
        assert op in stdout
    ops = {(r["operation"], r["frame"], r["dtype"]) for r in data["rows"]}
    for frame in ("ned", "android", "win8"):
        for dtype in ("float64", "float32"):
            assert ("angles(R)", frame, dtype) in ops
            assert ("matrix(roll, pitch, yaw)", frame, dtype) in ops
            assert ("angles_from_quaternion(q)", frame, dtype) in ops
    assert all(r["N"] == 1000 for r in data["rows"] if r["operation"] != "angles(R) one 3x3")
    assert all(r["ours_s"] is None or r["ours_s"] > 0 for r in data["rows"])


def test_every_target_is_marked(run):
    stdout, data = run
    labels = [t["target"] for t in data["targets"]]
    for start in TARGETS:
        assert any(label.startswith(start) for label in labels), start
    for t in data["targets"]:
        assert t["status"] in STATUSES
        assert f"[{t['status']:>13}] {t['target']}" in stdout
        if t["status"] != "not available":
            assert t["measured"] is not None
    # the command line is opt-in (--cli / --full): --quick marks it "not available"
    assert all(t["status"] == "not available" for t in data["targets"] if t["target"].startswith("cli"))


def test_quick_judges_no_target_measured_at_its_small_n(run):
    stdout, data = run
    assert "NOT met" not in stdout
    assert "N = 1e3 is too small to judge a target" in stdout
    for t in data["targets"]:
        if t["status"] != "not available" and not t["target"].startswith("one sample"):
            assert t["status"] == "N too small", t
    # the N = 1 call is not a matter of N: judged
    assert {t["status"] for t in data["targets"] if t["target"].startswith("one sample")} <= {"met", "NOT met"}


def test_every_table_says_where_its_figures_come_from(run):
    stdout, data = run
    simd = data["machine"]["simd"]
    assert simd["found"] or simd["not_found"]  # NumPy's dispatch list, as np.show_runtime() has it
    tables = ["# timed with the wall clock; available:", "# the real-log features", "targets (ratios"]
    for title in tables:
        before = stdout[: stdout.index(title)].splitlines()[-3:]
        assert before[0].startswith("# processor: ") and data["machine"]["cpu"] in before[0]
        assert before[1].startswith("# NumPy ") and "found" in before[1] and "not found" in before[1]
        assert before[2].startswith("# libm: ")


def test_scipy_mapping_was_checked(run):
    _, data = run
    if not data["available"]["scipy"]:
        pytest.skip("scipy not installed")
    for name in ("ned", "android", "win8"):
        check = data["scipy_mapping_check"][name]
        assert check["matrix_max_abs_diff"] < 1e-12 and check["angles_reconstruction_max_abs_diff"] < 1e-12
