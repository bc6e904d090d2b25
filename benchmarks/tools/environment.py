"""Where a benchmark figure comes from: the processor, NumPy's SIMD extensions and the libm in use.

NumPy compiles its ufuncs for several instruction sets and picks one at run time. On a processor
without AVX-512 (``X86_V4`` not found) its ``arctan2``, ``arcsin``, ``sin`` and ``cos`` in float64
are loops over the platform's scalar libm, 20-50 times the cost of a multiplication, while with
AVX-512 they run vectorised; a timing that involves them says little without these lines.
"""

from __future__ import annotations

import os
import platform
from pathlib import Path

import numpy as np


def processor() -> str:
    """The processor's model name (``/proc/cpuinfo``), else what :mod:`platform` reports."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def numpy_simd() -> dict:
    """NumPy's SIMD extensions, as ``np.show_runtime()`` reports them: baseline, found, not found."""
    try:
        from numpy._core._multiarray_umath import __cpu_baseline__, __cpu_dispatch__, __cpu_features__
    except ImportError:  # NumPy < 2
        try:
            from numpy.core._multiarray_umath import __cpu_baseline__, __cpu_dispatch__, __cpu_features__
        except ImportError:
            return {"baseline": [], "found": [], "not_found": []}
    return {"baseline": list(__cpu_baseline__),
            "found": [f for f in __cpu_dispatch__ if __cpu_features__.get(f)],
            "not_found": [f for f in __cpu_dispatch__ if not __cpu_features__.get(f)]}


def libm() -> str:
    """The C library and the math library this process has loaded, e.g. ``glibc 2.36 (/usr/lib/.../libm.so.6)``."""
    name, version = platform.libc_ver()
    path = ""
    try:
        for line in Path("/proc/self/maps").read_text().splitlines():
            mapped = line.split()[-1]
            if "/libm." in mapped or "/libm-" in mapped:
                path = mapped
                break
    except OSError:
        pass
    libc = f"{name} {version}".strip() or platform.system()
    return f"{libc} ({path})" if path else libc


def machine() -> dict:
    """Everything a result file records about where it was measured."""
    import scipy

    import sensorframes as sf

    try:
        load = os.getloadavg()
    except OSError:
        load = None
    return {"cpu": processor(), "nproc": os.cpu_count(), "python": platform.python_version(),
            "numpy": np.__version__, "scipy": scipy.__version__, "sensorframes": sf.__version__,
            "platform": platform.platform(), "simd": numpy_simd(), "libm": libm(), "loadavg": load}


def describe(info: dict) -> list[str]:
    """The lines printed above every table."""
    simd = info["simd"]
    load = "" if info.get("loadavg") is None else ", load " + "/".join(f"{v:.1f}" for v in info["loadavg"])
    return [f"# processor: {info['cpu']}, {info['nproc']} CPUs{load}",
            f"# NumPy {info['numpy']} SIMD: baseline {' '.join(simd['baseline']) or '-'}; "
            f"found {' '.join(simd['found']) or '-'}; not found {' '.join(simd['not_found']) or '-'}",
            f"# libm: {info['libm']}; Python {info['python']}, SciPy {info['scipy']}, {info['platform']}"]
