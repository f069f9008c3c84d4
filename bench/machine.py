"""Machine and version facts for the report header (CPU, cores, load, library versions, git state of src/)."""

from __future__ import annotations

import os
import platform
import subprocess
from pathlib import Path

import numba
import numpy as np
import scipy

import fricobs

HERE = Path(__file__).resolve().parent


def _repo_relative(path: Path) -> str:
    """``path`` relative to the repository (no machine paths in the report)."""
    try:
        return str(path.relative_to(HERE.parent))
    except ValueError:
        return path.name


def machine() -> dict:
    """CPU model, core count, load average, versions, fricobs location and git HEAD / dirty files in src/."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    git = {}
    env = dict(os.environ, GIT_OPTIONAL_LOCKS="0")  # read-only: no index refresh
    try:
        root = HERE.parent
        git["head"] = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=root, env=env,
                                     capture_output=True, text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--", "src"], cwd=root, env=env,
                               capture_output=True, text=True, check=True).stdout
        git["src_dirty"] = ", ".join(line[3:] for line in dirty.splitlines() if line.strip())
    except (OSError, subprocess.CalledProcessError):
        pass
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "load": os.getloadavg() if hasattr(os, "getloadavg") else None,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "numba": numba.__version__,
        "fricobs": getattr(fricobs, "__version__", "?"),
        "fricobs_path": _repo_relative(Path(fricobs.__file__).resolve().parent),
        **git,
    }
