"""benchmarks/machine.py: every benchmark prints the machine's load average with its figures
(a wall time on a shared machine means little without it)."""

import os
import re
import sys
import time
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import machine  # noqa: E402


def _numbers(text):
    return [float(v) for v in re.findall(r"min (\d+\.\d\d)", text)]


def test_print_machine_gives_the_load_average(capsys):
    before = os.getloadavg()
    machine.print_machine()
    after = os.getloadavg()
    out = capsys.readouterr().out
    assert out.startswith("machine: ") and out.count("\n") == 1
    m = re.search(r"load_average=(1 min \S+, 5 min \S+, 15 min [\d.]+)", out)
    assert m, out
    shown = _numbers(m.group(1))
    assert len(shown) == 3
    for v, lo, hi in zip(shown, before, after):  # what the system said, to the printed digits
        assert min(lo, hi) - 0.006 <= v <= max(lo, hi) + 0.006
    assert re.search(rf"cores={os.cpu_count()};", out)


def test_load_during_a_run_is_sampled(monkeypatch):
    seq = iter([(2.0, 1, 1)] + [(v, 1, 1) for v in (3.5, 4.25, 3.0)] + [(2.5, 1, 1)] * 100)
    monkeypatch.setattr(machine, "load_average", lambda: next(seq))
    with machine.LoadDuring(every=0.05) as load:
        time.sleep(0.5)
    assert load.before == 2.0
    assert load.samples[:3] == [3.5, 4.25, 3.0] and len(load.samples) >= 4
    assert str(load) == "1 min: 2.00 before, 2.50-4.25 during"


def test_no_load_average_reads_na(monkeypatch):
    monkeypatch.setattr(machine, "load_average", lambda: None)
    assert machine.load_text() == "n/a"
    with machine.LoadDuring(every=0.01) as load:
        pass
    assert str(load) == "n/a"


@pytest.mark.parametrize("name", ["bench_paper.py", "bench_basins.py", "bench_cli.py",
                                  "bench_continuation.py", "bench_core.py", "bench_explorer.py",
                                  "bench_sweep.py"])
def test_every_benchmark_prints_the_machine(name):
    text = (Path(machine.__file__).parent / name).read_text()
    assert "print_machine()" in text
