"""SIGTERM is handled like Ctrl-C by every command: staged outputs removed, a sweep's finished
chunks kept (and nothing left when none finished), one line, exit 143 (130 for Ctrl-C)."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from sweep_cases import CHAOTIC

from geardyn.cli import main
from geardyn.sweep import store as S

ROOT = Path(__file__).resolve().parents[1]


# ---- SIGTERM is handled like Ctrl-C ---------------------------------------------------------
def _write_case(path):
    path.write_text("[nondimensional]\n" + "".join(f"{k} = {v}\n" for k, v in CHAOTIC.items()))


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT / "src") + os.pathsep + env.get("PYTHONPATH", "")
    return env


def test_sigterm_removes_staged_outputs(tmp_path):
    """A command killed by SIGTERM while writing: exit 143, one line, nothing staged left."""
    out = tmp_path / "o"
    code = (
        "import os, signal, sys, time\n"
        "import geardyn.commands.simulate as C\n"
        "from geardyn.io import staged_outputs\n"
        "def run(args):\n"
        "    with staged_outputs(args.out) as stage:\n"
        "        (stage / 'response.nc').write_text('partial')\n"
        "        os.kill(os.getpid(), signal.SIGTERM)\n"
        "        time.sleep(5)\n"
        "C.run = run\n"
        "from geardyn.cli import main\n"
        f"sys.exit(main(['simulate', 'paper', '--omega', '1', '--out', {str(out)!r}]))\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=_env(),
                       timeout=60)
    assert r.returncode == 143, (r.returncode, r.stderr)
    assert r.stderr == "geardyn: terminated\n"
    assert not out.exists()  # created by the command, so removed with its staging folder


def _sweep_args(cfg, out, n=512):
    # four chunks of 128 RK4 lanes, each a second or more: the run is stopped by the test
    # after its first chunk, and the in-process sweep that must find the folder locked may
    # first have to compile its kernels (a fresh cache)
    return [sys.executable, "-m", "geardyn.cli", "sweep", str(cfg), "--omega", "0.7", "1.2",
            str(n), "--periods", "2000", "--transient", "100", "--samples", "20", "--out",
            str(out)]


def _lines(err: str) -> str:
    """stderr without the line a first run of a layout prints while it compiles its kernels
    (a cold cache)."""
    return "".join(line for line in err.splitlines(keepends=True)
                   if not line.startswith("compiling kernels for this gearbox"))


def _finished(chunks):
    """The finished chunk files (not the temporary ones being written)."""
    return sorted(p.name for p in chunks.glob("*.npz") if not p.name.startswith("."))


def _wait_for(pred, proc, limit=120):
    t0 = time.time()
    while not pred():
        assert proc.poll() is None, proc.communicate()
        assert time.time() - t0 < limit
        time.sleep(0.01)


#: SIGTERM ends like Ctrl-C: (signal, exit status, the word of the one line)
SIGNALS = [(signal.SIGTERM, 143, "terminated"), (signal.SIGINT, 130, "interrupted")]


@pytest.mark.parametrize("sig, status, word", SIGNALS)
def test_signal_during_a_sweep_keeps_finished_chunks_and_locks_out_others(sig, status, word,
                                                                          tmp_path, capsys):
    cfg = tmp_path / "case.toml"
    _write_case(cfg)
    out = tmp_path / "run"
    chunks = out / "chunks"
    proc = subprocess.Popen(_sweep_args(cfg, out), stderr=subprocess.PIPE, text=True,
                            stdout=subprocess.DEVNULL, env=_env())
    _wait_for(lambda: _finished(chunks), proc)
    # a second sweep into the same folder while the first runs: one line, nothing touched
    names = _finished(chunks) + ["plan.json"]
    assert main(["sweep", str(cfg), "--omega", "0.7", "1.2", "5", "--periods", "40",
                 "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"--out '{out}' is in use by another sweep (pid " \
        f"{proc.pid}" in err, err
    assert set(names) <= {p.name for p in chunks.iterdir()}
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == status, err
    err = _lines(err)
    assert err.count("\n") == 1 and err.startswith(f"geardyn: {word}; finished chunks are in")
    left = sorted(p.name for p in chunks.iterdir())
    assert "plan.json" in left and S.LOCK_FILE not in left
    assert 1 <= len([n for n in left if n.endswith(".npz")]) < 4
    assert not any(n.startswith(".") for n in left) and not (out / "sweep.nc").exists()


@pytest.mark.parametrize("sig, status, word", SIGNALS)
def test_signal_before_any_chunk_leaves_nothing(sig, status, word, tmp_path):
    cfg = tmp_path / "case.toml"
    _write_case(cfg)
    out = tmp_path / "run"
    proc = subprocess.Popen(_sweep_args(cfg, out), stderr=subprocess.PIPE, text=True,
                            stdout=subprocess.DEVNULL, env=_env())
    _wait_for(lambda: (out / "chunks" / "plan.json").exists(), proc)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == status, err
    assert _lines(err) == f"geardyn: {word}\n"
    assert not out.exists()  # the sweep created it: no plan.json, no chunks folder, no lock


# ---- a long compiled run stops within about a second ----------------------------------------
def _cpu_seconds(pid: int) -> float:
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


LONG_RUNS = [
    pytest.param(["simulate", "paper", "--omega", "1.2", "--method", "rk4", "--transient",
                  "100000000"], signal.SIGINT, 130, "interrupted", id="simulate-rk4-SIGINT"),
    pytest.param(["sweep", "paper", "--omega", "1", "2", "2", "--periods", "100000000"],
                 signal.SIGTERM, 143, "terminated", id="sweep-SIGTERM"),
    # one period T of 3e7 steps, a minute (as a hunting-tooth train's T of 10^5 mesh cycles):
    # the slices end inside it
    pytest.param(["simulate", "paper", "--omega", "1e-7", "--transient", "1000"],
                 signal.SIGINT, 130, "interrupted", id="simulate-adaptive-long-period-SIGINT"),
    pytest.param(["simulate", "paper", "--omega", "1.2", "--transient", "100000000"],
                 signal.SIGTERM, 143, "terminated", id="simulate-adaptive-SIGTERM",
                 marks=pytest.mark.slow),
    pytest.param(["sweep", "paper", "--omega", "1", "2", "2", "--periods", "100000000"],
                 signal.SIGINT, 130, "interrupted", id="sweep-SIGINT", marks=pytest.mark.slow),
]


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")
@pytest.mark.parametrize("args, sig, status, word", LONG_RUNS)
def test_a_long_compiled_run_stops_within_seconds(args, sig, status, word, tmp_path):
    """10^8 mesh periods (hours), or periods T of millions of steps each: the kernels run in
    slices of about 0.25 s (a step budget per compiled call, so a slice may end inside a
    period), so a signal is seen between two slices; the command ends with its one line, its
    status and nothing written, within seconds rather than at the end of the run or of the
    period (it once took 30 s and more; 220 s on a long-period train)."""
    out = tmp_path / "o"
    proc = subprocess.Popen([sys.executable, "-m", "geardyn.cli", *args, "--out", str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            env=_env())
    # computing: past the imports and the checks (a second or so of CPU), well into the run
    _wait_for(lambda: _cpu_seconds(proc.pid) > 3.0, proc)
    t0 = time.perf_counter()
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    waited = time.perf_counter() - t0
    assert proc.returncode == status, err
    # the one line (after the warnings of the checks, e.g. a short transient)
    assert err.splitlines()[-1] == f"geardyn: {word}" and "Traceback" not in err, err
    assert not out.exists()
    assert waited < 10.0, f"{waited:.1f} s from the signal to the exit"


# ---- a reader that closes the pipe early ----------------------------------------------------
@pytest.mark.parametrize("args, unbuffered", [
    (["params", "examples/idler_train.toml"], False),
    (["params", "examples/idler_train.toml"], True),   # the print itself fails, not the flush
    (["params", "paper", "--json"], False),
    (["--help"], False),
    (["simulate", "--help"], False),
    (["modes", "examples/idler_train.toml", "--out", "{tmp}/modes"], True),
])
def test_a_closed_output_pipe_ends_quietly_with_status_141(args, unbuffered, tmp_path):
    """``geardyn params case.toml | head``: the reader goes before the command has printed
    (here it closes its end before the command starts, so the first write finds no reader):
    no traceback and no "Exception ignored" at exit, only the status 141 (128 + SIGPIPE).
    Buffered (the usual standard output into a pipe) the error comes when the output is
    flushed; unbuffered (PYTHONUNBUFFERED) in the first print."""
    args = [a.format(tmp=tmp_path) for a in args]
    env = _env()
    env.pop("PYTHONUNBUFFERED", None)
    if unbuffered:
        env["PYTHONUNBUFFERED"] = "1"
    r, w = os.pipe()
    os.close(r)
    try:
        p = subprocess.run([sys.executable, "-m", "geardyn.cli", *args], stdout=w,
                           stderr=subprocess.PIPE, text=True, env=env, cwd=ROOT, timeout=300)
    finally:
        os.close(w)
    assert p.returncode == 141, (p.returncode, p.stderr)
    assert "Traceback" not in p.stderr and "Exception ignored" not in p.stderr, p.stderr
    assert "BrokenPipe" not in p.stderr, p.stderr
