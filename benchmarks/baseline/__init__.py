"""geardyn 0.1's pair kernels, frozen here as the baseline of the kernel benchmarks
(``benchmarks/bench_sweep.py``) and of the same-numbers test (``tests/test_model_layer.py``)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

PAIR_KERNELS_V01 = Path(__file__).resolve().parent / "pair_kernels_v01.py"


def pair_kernels_v01():
    """The frozen module, compiled once per process (numba's cache records it by name)."""
    name = "geardyn_pair_kernels_v01"
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, PAIR_KERNELS_V01)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod
