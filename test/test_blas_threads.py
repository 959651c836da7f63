"""The console scripts run BLAS on one thread unless the environment says otherwise: the
variable is set before numpy loads OpenBLAS (a real process through the entry point)."""

from __future__ import annotations

import os
import subprocess
import sys

CODE = (
    "import os, sys; from drillstring_sim.cli import entry; loaded = 'numpy' in sys.modules; "
    "entry.launch('numpy:show_config', 130); "
    "print(loaded, os.environ['OPENBLAS_NUM_THREADS'], os.environ['OMP_NUM_THREADS'])"
)


def run(**env: str) -> str:
    base = {
        k: v for k, v in os.environ.items() if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
    }
    out = subprocess.run(
        [sys.executable, "-c", CODE], env={**base, **env}, capture_output=True, text=True, timeout=60, check=True
    )
    return out.stdout.strip().splitlines()[-1]


def test_one_blas_thread_by_default_set_before_numpy_loads():
    assert run() == "False 1 1"


def test_an_explicit_thread_count_wins():
    assert run(OPENBLAS_NUM_THREADS="2") == "False 2 1"
