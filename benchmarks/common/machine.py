"""Where a benchmark's numbers were measured: the machine, its BLAS kernels, the package versions.

Times depend on the machine, and so can the solver's path: OpenBLAS picks its kernels
for the CPU at load time (Haswell, SkylakeX, Zen, ...), and kernels that sum in another
order round differently (the effort-only 32-link chain took 434 iterations on one
machine, 618 on another). So every results file names the CPU and the kernel set.
"""

from __future__ import annotations

import contextlib
import os
import platform
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

VERSIONS = ("numpy", "scipy", "pin", "daqp", "piqp")


def cpu_model() -> str:
    """The CPU's model name (from /proc/cpuinfo where there is one)."""
    with contextlib.suppress(OSError):
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    return platform.processor() or platform.machine()


def blas_kernels() -> str | None:
    """Each loaded BLAS and the kernel set it chose for this CPU: 'numpy: openblas 0.3.31 Haswell; ...'."""
    from threadpoolctl import threadpool_info

    found = []
    for lib in threadpool_info():
        if lib.get("user_api") == "blas":
            owner = Path(lib.get("filepath", "")).parent.name.removesuffix(".libs")
            about = " ".join(str(lib[k]) for k in ("internal_api", "version", "architecture") if lib.get(k))
            found.append(f"{owner}: {about}")
    return "; ".join(found) or None


def machine_info(packages: tuple[str, ...] = VERSIONS) -> dict:
    """Platform, CPU, BLAS kernels and threads, load average and ``packages``' versions."""
    versions = {}
    for name in packages:
        with contextlib.suppress(PackageNotFoundError):
            versions[name] = version(name)
    return {
        "platform": platform.platform(),
        "python": platform.python_version(),
        "cpus": os.cpu_count(),
        "cpu": cpu_model(),
        "blas": blas_kernels(),
        "OPENBLAS_NUM_THREADS": os.environ.get("OPENBLAS_NUM_THREADS"),
        "load_average": list(os.getloadavg()),
        "versions": versions,
    }
