"""Machine description printed with every benchmark, with the machine's load.

On a shared machine a benchmark's wall time grows with what else runs on its cores, so every
figure is printed beside the load average (the number of runnable processes, averaged over the
last 1, 5 and 15 minutes; above the number of cores the benchmark waits for the CPU):
:func:`print_machine` prints it at the start, :class:`LoadDuring` samples it during a run.
"""

from __future__ import annotations

import os
import platform
import threading


def load_average() -> tuple[float, float, float] | None:
    """The 1-, 5- and 15-minute load averages, or None where the system has none."""
    try:
        return tuple(float(v) for v in os.getloadavg())
    except (OSError, AttributeError):
        return None


def load_text(load=None) -> str:
    """``load`` (default: now) as ``1 min 3.31, 5 min 2.90, 15 min 2.10``, or ``n/a``."""
    load = load_average() if load is None else load
    if load is None:
        return "n/a"
    return ", ".join(f"{m} min {v:.2f}" for m, v in zip((1, 5, 15), load))


class LoadDuring:
    """The 1-minute load average sampled every ``every`` seconds while the ``with`` block runs
    (a background thread), for a figure's "measured under a load of ...":

        with LoadDuring() as load:
            run()
        print(f"{seconds:.1f} s (load average {load})")    # e.g. "3.12 before, 3.05-4.87 during"
    """

    def __init__(self, every: float = 1.0):
        self.every = float(every)
        self.before: float | None = None
        self.samples: list[float] = []
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def _one(self):
        load = load_average()
        if load is not None:
            self.samples.append(load[0])

    def _run(self):
        while not self._stop.wait(self.every):
            self._one()

    def __enter__(self):
        load = load_average()
        self.before = None if load is None else load[0]
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join()
        self._one()  # at the end too: a run shorter than one interval has a sample
        return False

    def __str__(self) -> str:
        if self.before is None and not self.samples:
            return "n/a"
        before = "n/a" if self.before is None else f"{self.before:.2f}"
        during = (f"{min(self.samples):.2f}-{max(self.samples):.2f}" if self.samples else "n/a")
        return f"1 min: {before} before, {during} during"


def machine_info() -> dict:
    cpu = platform.processor() or "unknown"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    import numba
    import numpy
    import scipy
    try:
        mem = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2 ** 30
    except (ValueError, OSError):
        mem = float("nan")
    return {"cpu": cpu, "cores": os.cpu_count(), "memory_GiB": round(mem, 1),
            "load_average": load_text(), "python": platform.python_version(),
            "numpy": numpy.__version__, "scipy": scipy.__version__, "numba": numba.__version__,
            "numba_threads": numba.get_num_threads(), "platform": platform.platform()}


def print_machine() -> None:
    info = machine_info()
    print("machine: " + "; ".join(f"{k}={v}" for k, v in info.items()))
