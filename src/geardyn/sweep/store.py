"""Finished chunks on disk, for ``resume``.

Layout inside the output folder::

    chunks/plan.json        what the sweep is (a hash of every setting that changes a number)
    chunks/<key>.npz        one finished chunk (written to a temporary file, then renamed),
                            tagged with the plan's hash
    chunks/lock             while a sweep runs: its process id and host

A chunk file appears complete or not at all (``os.replace``), so a sweep killed at any moment
leaves only whole chunks; ``resume`` loads them and computes the rest. A chunk whose tag is not
the plan's hash (another sweep's) is refused, and a second sweep into a folder whose lock is held
by a running process is refused: two sweeps never mix their chunks.
"""

from __future__ import annotations

import json
import os
import socket
import tempfile
import time
from pathlib import Path

import numpy as np

from ..errors import ConfigError
from ..io import atomic_write_text, ensure_output_dir

CHUNK_DIR = "chunks"
LOCK_FILE = "lock"
FIELDS = ("indices", "poincare", "final", "stats", "lyapunov", "failed", "reason")
#: the field of a chunk file holding the hash of its sweep's plan
TAG = "plan_hash"


def _alive(pid: int) -> bool:
    """Whether process ``pid`` runs (on this host)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # e.g. someone else's process
        return True
    return True


class FolderLock:
    """``folder/lock``, created atomically (``O_CREAT | O_EXCL``) with this process's id and
    host. A lock whose process is gone (same host) is stale and taken over; any other is a
    one-line :class:`~geardyn.errors.ConfigError` naming the folder."""

    def __init__(self, folder: Path, out_dir):
        self.path = Path(folder) / LOCK_FILE
        self.out_dir = out_dir
        self.held = False

    def acquire(self) -> None:
        me = f"{os.getpid()} {socket.gethostname()} {time.strftime('%Y-%m-%d %H:%M:%S')}\n"
        for _ in range(3):
            try:
                fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                if self._stale():
                    self.path.unlink(missing_ok=True)
                    continue
                raise ConfigError(self._busy_message()) from None
            with os.fdopen(fd, "w") as f:
                f.write(me)
            self.held = True
            return
        raise ConfigError(self._busy_message())

    def _owner(self):
        try:
            pid, host, *since = self.path.read_text().split()
            return int(pid), host, " ".join(since)
        except (OSError, ValueError):
            return None

    def _stale(self) -> bool:
        owner = self._owner()
        if owner is None:
            return False  # being written, or unreadable: not ours to remove
        pid, host, _ = owner
        return host == socket.gethostname() and pid != os.getpid() and not _alive(pid)

    def _busy_message(self) -> str:
        owner = self._owner()
        who = (f"pid {owner[0]} on {owner[1]}, since {owner[2]}" if owner
               else "a process not known")
        return (f"--out '{self.out_dir}' is in use by another sweep ({who}); wait for it to "
                f"finish or choose another --out (if no sweep runs there, delete "
                f"'{self.path}')")

    def release(self) -> None:
        if self.held:
            self.path.unlink(missing_ok=True)
            self.held = False


class ChunkStore:
    """Finished chunks of one sweep in ``out_dir/chunks``."""

    def __init__(self, out_dir, plan: dict, resume: bool):
        self.out_dir = out_dir
        self.dir = Path(out_dir) / CHUNK_DIR
        self.plan = plan
        # the folders this store creates (the chunks folder and any missing ones above it,
        # deepest first), so that discard_if_empty removes exactly those
        self._created = []
        d = self.dir
        while not d.exists() and d != d.parent:
            self._created.append(d)
            d = d.parent
        ensure_output_dir(self.dir.parent)  # one-line error if --out is a file
        ensure_output_dir(self.dir)
        self.lock = FolderLock(self.dir, out_dir)
        try:
            self.lock.acquire()  # before anything in the folder is read or removed
            self._open(resume)
        except BaseException:  # another sweep's folder: leave it as it is
            self.lock.release()
            self._remove_created()
            raise

    def _open(self, resume: bool) -> None:
        plan_file = self.dir / "plan.json"
        if resume and plan_file.exists():
            old = json.loads(plan_file.read_text())
            if old.get("hash") != self.plan["hash"]:
                raise ConfigError(
                    f"--resume: the finished chunks in '{self.dir}' belong to a different sweep "
                    f"({old.get('summary', '?')}); rerun without --resume to start again, or "
                    "choose another --out")
        else:
            for f in self.dir.glob("*.npz"):  # a fresh start: drop chunks of an earlier sweep
                f.unlink()
            atomic_write_text(plan_file, json.dumps(self.plan, indent=1) + "\n")

    def close(self, failed: bool = False) -> None:
        """Release the folder's lock; after a ``failed`` sweep also :meth:`discard_if_empty`."""
        self.lock.release()
        if failed:
            self.discard_if_empty()

    def finished(self) -> int:
        """Number of finished chunk files in the store."""
        if not self.dir.is_dir():
            return 0
        return sum(1 for f in self.dir.glob("*.npz") if not f.name.startswith("."))

    def discard_if_empty(self) -> bool:
        """After a failed sweep: when no chunk has finished, remove ``plan.json``, the chunks
        folder and the folders above it that this store created, if they are then empty, so
        that nothing is left behind. Finished chunks are kept (``resume`` needs them). Returns
        True when the store was discarded."""
        if self.finished() or self.dir.joinpath(LOCK_FILE).exists() and not self.lock.held:
            return False  # chunks to keep, or another sweep's folder
        self.lock.release()
        (self.dir / "plan.json").unlink(missing_ok=True)
        try:
            self.dir.rmdir()  # only when empty
        except OSError:
            return True
        self._remove_created()
        return True

    def _remove_created(self) -> None:
        """Remove the folders this store created, deepest first, while they are empty."""
        for d in self._created:
            if not d.exists():
                continue
            try:
                d.rmdir()
            except OSError:
                break

    def path(self, key: str) -> Path:
        return self.dir / f"{key}.npz"

    def load(self, key: str) -> dict | None:
        p = self.path(key)
        if not p.exists():
            return None
        try:
            with np.load(p, allow_pickle=False) as z:
                res = {k: z[k] for k in FIELDS}
                tag = str(z[TAG]) if TAG in z.files else None
        except (OSError, ValueError, KeyError):  # an unreadable file is recomputed
            return None
        if tag != self.plan["hash"]:
            raise ConfigError(
                f"--resume: the chunk file '{p}' belongs to another sweep than "
                f"'{self.dir / 'plan.json'}' ({self.plan.get('summary', '?')}); rerun without "
                "--resume to start again, or choose another --out")
        res["key"] = key
        return res

    def save(self, res: dict) -> None:
        fd, tmp = tempfile.mkstemp(prefix=f".{res['key']}.", suffix=".npz", dir=self.dir)
        try:
            with os.fdopen(fd, "wb") as f:
                np.savez(f, **{k: np.asarray(res[k]) for k in FIELDS},
                         **{TAG: np.asarray(self.plan["hash"])})
            os.replace(tmp, self.path(res["key"]))
        except BaseException:
            if os.path.exists(tmp):
                os.unlink(tmp)
            raise


def remove_finished(out_dir) -> None:
    """Remove a finished run's chunk store from ``out_dir``: ``chunks/plan.json``, the chunk
    files and the folder when it is then empty (a run whose result is written and that keeps no
    chunks, as ``basins`` does). Anything else in the folder is left, and so is a folder whose
    lock another run holds."""
    d = Path(out_dir) / CHUNK_DIR
    if not d.is_dir() or (d / LOCK_FILE).exists():
        return
    for f in d.glob("*.npz"):
        f.unlink(missing_ok=True)
    (d / "plan.json").unlink(missing_ok=True)
    try:
        d.rmdir()
    except OSError:
        pass
