"""Helpers shared by the benchmark scripts (run as ``python benchmarks/NAME.py``)."""

from __future__ import annotations

import platform
import subprocess

import numpy as np


def cpu_model() -> str:
    """The CPU's model name as lscpu gives it (platform.processor() where lscpu fails)."""
    model = platform.processor()
    try:
        lscpu = subprocess.run(["lscpu"], capture_output=True, text=True).stdout
        model = next(line.split(":", 1)[1].strip() for line in lscpu.splitlines()
                     if line.startswith("Model name"))
    except (OSError, StopIteration):
        pass
    return model


def random_pairs(n: int, half_width: float, seed: int, radius: float):
    """n random (start, goal) pairs, shape (n, 3) each: positions uniform in a square of
    half-width ``half_width`` radii, headings uniform in [-pi, pi)."""
    rng = np.random.default_rng(seed)
    w = half_width * radius

    def states():
        return np.column_stack([rng.uniform(-w, w, n), rng.uniform(-w, w, n),
                                rng.uniform(-np.pi, np.pi, n)])

    return states(), states()
