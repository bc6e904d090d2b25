"""The ``sensorframes`` command's arguments: one sub-parser per command, choices read from the tables
(frames, conventions, units, methods) when the parser is built."""

from __future__ import annotations

import argparse
import re
import sys
from collections.abc import Sequence

import sensorframes as sf

from ..calibration.exports import PEERS
from ..orient.block import OFFLINE_MAX_ROWS
from ..orient.engines import METHODS
from ..readers.read import BATCH_ROWS, BLOCK_BYTES
from ..writers import WRITERS
from . import commands, listen
from .convert import REPRESENTATIONS, convention_names
from .run import default_threads
from .vocabulary import add_given, flag

PROG = commands.PROG


# ---------------------------------------------------------------------------------------------
# argument parsing

_ORIENT_EPILOG = """\
examples:
  sensorframes orient                                   # the bundled x-io sample: summary + first rows
  sensorframes orient log.csv -o orientation.parquet    # x-io layout recognised from the header
  sensorframes orient phone.csv.gz --axes ENU --accel-sign acceleration --accel-units m/s^2 \\
      --frame android -o out.csv
  sensorframes orient log.csv --accel AX,AY,AZ --mag MX,MY,MZ --axes NWU --accel-sign gravity
  sensorframes orient logs/ --engine dask -o oriented/  # a Parquet dataset on a Dask cluster

Recognised layouts: x-io (NWU, acceleration-positive, units in the names), Sensor Logger folders
or zips (merged on time; Metadata.csv, Orientation.csv, Location.csv read), phyphox, SensorLog
(iOS, gravity-positive, g, per-sensor clocks aligned), AndroSensor, PX4 ULog (.ulg: FRD, m/s^2,
gauss, GPS position and date), accel_x-style names and plain (ax,ay,az, optional mx,my,mz,
gx,gy,gz, time/t). Flags override what the header or the log's metadata say. What none says
(units, accelerometer sign, magnetometer axes) is taken from the data when the evidence is strong
(stated in the summary), else refused (exit 1) naming every flag still needed; see `sensorframes
inspect LOG`. The sensor axes are never assumed: a layout states them or --axes does (a phone is
ENU). Without a magnetometer: 6-axis fusion (heading relative to the start) or, without a
gyroscope either, roll, pitch and tilt only.
Output columns: time, gyroscope (as read), roll, pitch, yaw, compass, tilt, inclination (deg),
q0..q3 (scalar first, global->sensor), valid (false on degenerate rows, which are kept and counted).
With fusion, --linear-acceleration and --vqf-state add columns before valid (see their help).
Without INPUT and without -o only the first 5 rows are printed, with the summary.
With --engine dask each file is one task (--continuous traces restart at each file).
Inputs are never written; OUTPUT appears whole or not at all (docs/contract.md).
Exit codes: 0 ok, 1 bad data or a failed write, 2 bad usage, 130/143 interrupted.
"""

_CONVERT_EPILOG = """\
examples:
  sensorframes convert orientation.csv --to-frame android -o android.csv          # Euler angles
  sensorframes convert quats.parquet --from-frame android-sm --to-repr quaternion --to-frame ned -o q.parquet
  sensorframes convert m.csv --columns a,b,c,d,e,f,g,h,i --from-repr matrix --to-repr euler
  sensorframes convert in_dir/ --engine dask --to-frame win8 -o out_dir/

Conventions: ned, android, win8 (the note's global->sensor R, q0>=0 quaternion, Euler angles);
android-sm (SensorManager: device->world matrix = R.T of android, rotation-vector quaternion);
windows (OrientationSensor: sensor->world matrix R.T and quaternion conj(q) of win8); scipy
(Rotation.from_matrix(R.T) of the NED orientation: matrix R.T, quaternion scalar last, --order xyzw).
Input columns found by name: q0..q3 or qw,qx,qy,qz,
r11..r33 (row-major), roll,pitch,yaw (deg); the time column passes through.
Exit codes: 0 ok, 1 bad data, 2 bad usage, 130/143 interrupted.
"""


def _bounded(lo: int, hi: int):
    """An argparse type: an integer in [lo, hi] (a usage error otherwise)."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
        if not lo <= value <= hi:
            raise argparse.ArgumentTypeError(f"must be between {lo} and {hi}, got {value}")
        return value

    return parse


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("-o", "--output", help="output file (.csv, .csv.gz, .parquet; a device such as /dev/null is "
                   "written to as it is); CSV on stdout if absent or - (sent when complete); an output folder with "
                   "--engine dask")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an existing OUTPUT (with --engine dask: a folder of Parquet files only)")
    p.add_argument("--continuous", action="store_true",
                   help="continuous angle traces (no wrap-around jumps), carried across chunks")
    p.add_argument("--on-error", choices=("fail", "skip"), default="fail",
                   help="malformed rows: fail (exit 1, default) or skip them and list them in the error report")
    p.add_argument("--error-report", metavar="PATH",
                   help="where skipped rows are listed (default OUTPUT.errors.csv)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar and no summary")
    p.add_argument("--engine", choices=("local", "dask"), default="local",
                   help="local (default) or dask: a Parquet dataset (folder or glob) -> a Parquet folder")
    p.add_argument("--scheduler", metavar="ADDRESS", help="with --engine dask: an existing Dask scheduler")
    p.add_argument("--workers", type=_bounded(1, 256), default=2,
                   help="with --engine dask: local worker processes (default 2)")
    p.add_argument("--threads", type=_bounded(1, 64), default=default_threads(),
                   help="local engine: compute threads, 1-64 (default: CPUs available, at most 4)")
    # bounded so that memory stays bounded: chunks in flight are threads + 1 blocks or batches
    p.add_argument("--block-size", type=_bounded(64, 1 << 30), default=BLOCK_BYTES, help=argparse.SUPPRESS)
    p.add_argument("--batch-rows", type=_bounded(1, 1 << 24), default=BATCH_ROWS, help=argparse.SUPPRESS)


_INSPECT_EPILOG = """\
examples:
  sensorframes inspect                              # the bundled x-io sample
  sensorframes inspect log.csv                      # units and conventions, with evidence and confidence
  sensorframes inspect log.csv --json               # one JSON object
  sensorframes inspect phone/ --location 48.1,11.6  # a Sensor Logger folder; the location settles the dip
  sensorframes inspect q.csv --quat a,b,c,d         # quaternion columns in file order

The report ends with the orient flags that encode the facts found with confidence >= 0.8.
Exit codes: 0 ok (whatever was found), 1 bad data, 2 bad usage.
"""


def _log_flags(p: argparse.ArgumentParser) -> None:
    """Flags of the log's conventions (issue 12): magnetometer axes, time unit, CSV delimiter."""
    add_given(p, "mag_axes")
    add_given(p, "time_units")
    p.add_argument("--delimiter", metavar="CHAR", help="CSV field delimiter: , ; tab | (default: sniffed)")


def _inspect_parser(sub) -> None:
    i = sub.add_parser("inspect", help="tell a log's units and conventions from its data",
                       description="Units and conventions of a sensor log told from its data (time unit and "
                       "rate; accelerometer, gyroscope and magnetometer units; accelerometer sign; magnetometer "
                       "axes; quaternion order, direction and earth frame), each with its evidence and a "
                       "confidence, and the orient flags they give.", epilog=_INSPECT_EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    i.add_argument("input", nargs="?", metavar="LOG", help="sensor log (.csv, .csv.gz, .parquet, .ulg, Sensor "
                   "Logger folder or zip; - for stdin); the bundled x-io sample if absent")
    i.add_argument("--json", action="store_true", help="print one JSON object")
    i.add_argument("--quat", metavar="A,B,C,D", help="quaternion columns, in file order")
    add_given(i, "location", metavar="LAT,LON", help="where the log was recorded (deg): settles the magnetic "
              "hemisphere, hence the accelerometer sign")
    add_given(i, "accel")
    add_given(i, "mag")
    add_given(i, "gyro", help="gyroscope column names")
    add_given(i, "time", help="time column name")
    i.add_argument("--delimiter", metavar="CHAR", help="CSV field delimiter: , ; tab | (default: sniffed)")
    i.add_argument("--rows", type=int, default=200_000, help=argparse.SUPPRESS)


def _calibrate_parser(sub) -> None:
    """The ``calibrate`` sub-command's arguments."""
    k = sub.add_parser("calibrate", help="fit the magnetometer's hard and soft iron from a log",
                       description="Fit hard iron (offset), soft iron (3x3) and field strength to a log's "
                       "magnetometer (models 4, 7, 10) and save them for `orient --mag-cal FILE`.",
                       epilog="examples:\n  sensorframes calibrate log.csv -o cal.json\n"
                              "  sensorframes orient log.csv --mag-cal cal.json -o out.csv\n\n"
                              "Record slow figure-eights through every orientation: a log turned about one axis "
                              "only cannot determine the soft iron.",
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    k.add_argument("input", metavar="INPUT", help="sensor log (.csv, .csv.gz, .parquet, .ulg, Sensor Logger "
                   "folder or zip; - for stdin)")
    k.add_argument("-o", "--output", help="calibration file to write (JSON); stdout if absent or -")
    k.add_argument("--overwrite", action="store_true", help="replace an existing OUTPUT")
    k.add_argument("--export", choices=tuple(PEERS),
                   help="write the calibration in a peer's form instead of JSON: matlab (magcal's A, b; uT), "
                        "fusion (x-io Fusion's softIronMatrix, hardIronOffset) or magneto (b, A-1)")
    k.add_argument("--model", type=int, choices=(4, 7, 10),
                   help="4: hard iron; 7: + diagonal soft iron; 10: + full soft iron (default: the largest the "
                        "data determine, trying 10, 7, 4)")
    for name in ("axes", "accel", "mag", "mag_units"):
        add_given(k, name, help=f"as for orient ({flag(name)})")
    # the evidence a fit is judged on: the other sensors, the time (rate) and where and when (field model)
    for name in ("gyro", "time", "accel_units", "gyro_units", "mag_axes", "time_units", "location", "date"):
        add_given(k, name, help=f"as for orient ({flag(name)}): evidence the fit is judged on")
    k.add_argument("--on-error", choices=("fail", "skip"), default="fail", help="malformed rows: fail or skip")
    k.add_argument("-q", "--quiet", action="store_true", help="no report")
    k.add_argument("--block-size", type=int, default=BLOCK_BYTES, help=argparse.SUPPRESS)
    k.add_argument("--batch-rows", type=int, default=BATCH_ROWS, help=argparse.SUPPRESS)


def _orient_options(o: argparse.ArgumentParser) -> None:
    """The input and convention flags of ``orient`` (and ``report``, which reads a log the same way)."""
    o.add_argument("input", nargs="?", metavar="INPUT",
                   help="sensor log (.csv, .csv.gz, .parquet; - for stdin); the bundled x-io sample if absent")
    o.add_argument("--frame", default="ned", choices=tuple(sf.FRAMES), help="output frame (default ned)")
    for name in ("axes", "accel_sign", "accel_units", "mag_units", "accel", "mag", "gyro", "time"):
        add_given(o, name)
    o.add_argument("--method", choices=METHODS,
                   help="ecompass (accelerometer + magnetometer per sample; the default without gyroscope), "
                        "vqf (gyro-aided fusion, streaming; the default with gyroscope columns), vqf-offline "
                        f"(whole file, forward-backward; at most {OFFLINE_MAX_ROWS:,} rows) or imufusion (x-io "
                        "Fusion's AHRS, streaming; no bias estimate)")
    add_given(o, "gyro_units")
    o.add_argument("--rate", type=float, metavar="HZ",
                   help="sample rate for fusion and --lpf (default: read from the time column)")
    o.add_argument("--lpf", type=float, metavar="COEF",
                   help="low-pass filter the eCompass orientation (the reference's filter, coefficient in (0, 1])")
    o.add_argument("--mag-cal", metavar="FILE|auto",
                   help="apply a magnetometer calibration saved by `sensorframes calibrate`, or fit one on "
                        "this log first (auto)")
    o.add_argument("--declination", type=float, metavar="DEG",
                   help="magnetic declination, east positive: adds declination and true_heading columns")
    add_given(o, "location")
    add_given(o, "date")


def _orient_outputs(o: argparse.ArgumentParser) -> None:
    """``orient``'s optional output columns beyond the orientation (issue 19), for fused methods."""
    o.add_argument("--linear-acceleration", action="store_true",
                   help="add lin_ax, lin_ay, lin_az (the output frame's sensor axes) and earth_ax, earth_ay, earth_az "
                        "(its earth axes: N, E, D for ned; E, N, U for android and win8): the accelerometer with "
                        "gravity removed, m/s^2, +north when accelerating north; needs --method vqf*")
    o.add_argument("--vqf-state", action="store_true",
                   help="add what VQF knows besides the orientation: gyro_bias_x, gyro_bias_y, gyro_bias_z and "
                        "gyro_bias_sigma (deg/s, frame axes), rest_detected and mag_dist_detected")


def _report_parser(sub) -> None:
    r = sub.add_parser("report", help="an interactive HTML page of a log's orientation",
                       description="Orient a log exactly as `orient` does (the same flags) and write one "
                       "self-contained HTML page: what was read and inferred, heading, tilt, roll and pitch "
                       "over time, and a 3D replay of the device. Opens offline.",
                       epilog="examples:\n  sensorframes report -o report.html --overwrite\n"
                              "  sensorframes report phone/ --axes ENU -o phone.html",
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    _orient_options(r)
    _log_flags(r)
    r.add_argument("-o", "--output", default="report.html", help="the HTML file (default report.html; - for stdout)")
    r.add_argument("--overwrite", action="store_true", help="replace an existing OUTPUT")
    r.add_argument("--continuous", action="store_true", help="continuous angle traces")
    r.add_argument("-q", "--quiet", action="store_true", help="print nothing but errors")
    r.add_argument("--block-size", type=_bounded(64, 1 << 30), default=BLOCK_BYTES, help=argparse.SUPPRESS)
    r.add_argument("--batch-rows", type=_bounded(1, 1 << 24), default=BATCH_ROWS, help=argparse.SUPPRESS)


def _compare_parser(sub) -> None:
    """The ``compare`` sub-command's arguments: ``orient``'s input and convention flags, and the estimate's."""
    c = sub.add_parser("compare", help="our orientation against the device's own estimate in the log",
                       description="Orient a log exactly as `orient` does (the same flags) and compare it with the "
                       "device's own estimate in the log (PX4 vehicle_attitude, Sensor Logger Orientation.csv, "
                       "SensorLog motionQuaternion, quaternion columns): tilt error (the angle between the two "
                       "verticals), heading error raw and after removing the constant offset, and the offset; "
                       "RMSE, median, 95th percentile and the worst 10 s, over the whole log and its moving and "
                       "still stretches. A log without an estimate is refused (exit 1).",
                       epilog="examples:\n  sensorframes compare flight.ulg\n  sensorframes compare phone/ --json",
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    _orient_options(c)
    _log_flags(c)
    c.add_argument("--json", action="store_true", help="print one JSON object")
    c.add_argument("--quat-order", choices=("wxyz", "xyzw"),
                   help="the estimate's component order, when neither its layout nor its data tell it")
    c.add_argument("--quat-direction", choices=("sensor->earth", "earth->sensor"),
                   help="the estimate's direction (docs/quaternions.md), when neither its layout nor its data tell it")
    c.add_argument("--quat-earth", metavar="AXES", help="the estimate's earth frame as axis letters (e.g. ENU)")
    c.set_defaults(continuous=False)
    c.add_argument("--block-size", type=_bounded(64, 1 << 30), default=BLOCK_BYTES, help=argparse.SUPPRESS)
    c.add_argument("--batch-rows", type=_bounded(1, 1 << 24), default=BATCH_ROWS, help=argparse.SUPPRESS)


SIGNED_VALUE_FLAGS = ("--location", "--mag-axes", "--declination")
"""Flags whose value may start with a minus sign (a southern latitude, ``-y,x,z``, a western declination)."""
_SIGNED_VALUE = re.compile(r"-(\d|\.\d|[xyzXYZ],)|-[^-\s]*,")


def join_signed_values(argv: Sequence[str]) -> list[str]:
    """``--location -33.9,18.4`` as ``--location=-33.9,18.4``: argparse takes a value that starts with ``-``
    and is not a plain negative number for an option ("expected one argument"); a value of a
    :data:`SIGNED_VALUE_FLAGS` flag that starts with a minus and a digit, or holds a comma, is joined to it."""
    out: list[str] = []
    args = list(argv)
    k = 0
    while k < len(args):
        a = args[k]
        if a in SIGNED_VALUE_FLAGS and k + 1 < len(args) and _SIGNED_VALUE.match(args[k + 1]):
            out.append(f"{a}={args[k + 1]}")
            k += 2
            continue
        out.append(a)
        k += 1
    return out


class _Parser(argparse.ArgumentParser):
    """An ``ArgumentParser`` that accepts the space form of a signed value (:func:`join_signed_values`)."""

    def parse_known_args(self, args=None, namespace=None):
        return super().parse_known_args(join_signed_values(sys.argv[1:] if args is None else args), namespace)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog=PROG, formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Sensor orientation in the Aerospace (NED), Android and Windows 8 coordinate systems.",
        epilog="examples:\n  sensorframes orient\n  sensorframes orient log.csv -o out.parquet\n"
               "  sensorframes figures -o figures/\n  sensorframes <command> --help")
    parser.add_argument("--version", action="version", version=f"{PROG} {sf.__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    conventions = convention_names()  # read now: frames added to sensorframes.FRAMES are choices

    o = sub.add_parser("orient", help="orientation of a sensor log: VQF fusion with a gyroscope, the eCompass without",
                       description="Orientation (roll, pitch, yaw, compass, tilt, inclination, quaternion) "
                       "per row of an accelerometer + magnetometer log.", epilog=_ORIENT_EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    _orient_options(o)
    _orient_outputs(o)
    o.add_argument("--format", choices=tuple(WRITERS),
                   help="write OUTPUT for other tools instead of a table: mcap (Foxglove; also chosen by a .mcap "
                        "name) or ros2bag (a ROS 2 bag folder, REP-103 ENU/FLU); needs the extra of that name")
    _common(o)
    _log_flags(o)  # issue 12: log conventions, and the inspect command
    _inspect_parser(sub)

    c = sub.add_parser("convert", help="re-express orientation columns in another frame or representation",
                       description="Re-express orientation columns (quaternion, matrix or Euler angles) in "
                       "another frame, convention or representation, row by row.", epilog=_CONVERT_EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    c.add_argument("input", metavar="INPUT", help="orientation table (.csv, .csv.gz, .parquet; - for stdin)")
    c.add_argument("--from-frame", choices=conventions,
                   help="input convention (default: told by the file's own roll, pitch, yaw beside its quaternion "
                        "or matrix, as orient writes them; refused otherwise)")
    c.add_argument("--from-repr", choices=REPRESENTATIONS,
                   help="input representation (default: quaternion, else matrix, else euler, as found)")
    c.add_argument("--columns", metavar="A,B,...", help="input orientation column names (4, 9 or 3)")
    c.add_argument("--order", choices=("wxyz", "xyzw"), help="input quaternion component order")
    c.add_argument("--to-frame", choices=conventions, help="output convention (default: the input's)")
    c.add_argument("--to-repr", default="euler", choices=REPRESENTATIONS,
                   help="output representation (default euler)")
    c.add_argument("--to-order", choices=("wxyz", "xyzw"),
                   help="output quaternion order (default: the convention's own, xyzw for scipy, else wxyz)")
    c.add_argument("--keep", metavar="COLS", help="more columns to pass through (comma-separated)")
    _common(c)

    _calibrate_parser(sub)
    _report_parser(sub)
    _compare_parser(sub)
    listen.add_parser(sub, _orient_options, _orient_outputs)

    f = sub.add_parser("figures", help="draw the note's 360-degree sweep figures as PNG files",
                       description="Draw the roll, pitch and yaw sweeps (Figures 2-2 to 4-4) of each system, "
                       "plain and continuous, and print the behaviour table they show.",
                       epilog="example:\n  sensorframes figures -o figures/",
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    f.add_argument("-o", "--output", default="figures", metavar="DIR", help="output folder (default ./figures)")
    f.add_argument("--overwrite", action="store_true", help="replace figures already in DIR")

    p = sub.add_parser("plot", help="time series of an orient output",
                       description="Plot roll, pitch, yaw/compass and inclination of an orient output.",
                       epilog="example:\n  sensorframes orient log.csv -o o.csv && sensorframes plot o.csv -o o.png",
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("file", metavar="ORIENTATION_FILE", help="an orient output (.csv, .csv.gz, .parquet)")
    p.add_argument("-o", "--output", metavar="PNG", help="output image (default: FILE with .png for its extension)")
    p.add_argument("--overwrite", action="store_true", help="replace an existing PNG")
    return parser
