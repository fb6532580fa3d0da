"""Running a plan of sweep chunks (analyses layer): here, in a process pool, or on Dask.

The sweeps, studies, maps (:mod:`geardyn.sweep.api`) and basins of attraction
(:mod:`geardyn.basins`) all hand their chunks to :func:`run_local` or :func:`run_dask`, which
store every finished chunk (so a stopped run loses nothing that was finished) and count it on a
:class:`Progress`.
"""

from __future__ import annotations

import os

from ..errors import ConfigError
from ..numerics import integrators
from . import engine as E


class Progress:
    """Counts the finished lanes (or points) of a run and reports them to ``callback(done,
    total)``."""

    def __init__(self, callback, total):
        self.cb, self.total, self.done = callback, total, 0

    def add(self, n):
        self.done += n
        if self.cb is not None:
            self.cb(self.done, self.total)


def finish(res, store, results, prog):
    """A finished chunk: kept in ``results``, stored (when there is a store), counted."""
    results[res["key"]] = res
    if store is not None:
        store.save(res)
    prog.add(len(res["indices"]))


def run_local(groups, results, store, prog, workers, method):
    """Run the chunks of ``groups`` not yet in ``results`` here: in chains (a chained sweep,
    each chunk started from the one before), in a process pool (point-by-point methods on
    several workers), or one after another."""
    import numba
    prev_threads = numba.get_num_threads()
    if workers is not None:
        numba.set_num_threads(min(workers, numba.config.NUMBA_NUM_THREADS))
    try:
        chained = groups and groups[0][0].chained
        pending = [[s for s in g if s.key not in results] for g in groups]
        pending = [g for g in pending if g]
        if not chained and not integrators.runs_lanes(method) and (workers or os.cpu_count() or 1) > 1 \
                and len(pending) > 1:
            run_pool(pending, results, store, prog, workers or os.cpu_count())
            return
        for g in pending:
            if chained:
                starts = [results.get(prev_key(s.key)) for s in g]
            else:
                starts = None
            for res in E.compute_chunks(g, starts):
                finish(res, store, results, prog)
    finally:
        numba.set_num_threads(prev_threads)


def run_pool(pending, results, store, prog, workers):
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed
    # fork where there is one: the adaptive kernel is serial (it never enters the OpenMP pool,
    # which does not survive a fork), the children start at once with the compiled code
    # loaded, and a script without an ``if __name__ == "__main__"`` guard still works
    methods = mp.get_all_start_methods()
    ctx = mp.get_context("fork" if "fork" in methods else "spawn")
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as ex:
        futs = [ex.submit(E.compute_chunk, s, None) for g in pending for s in g]
        try:
            for f in as_completed(futs):
                finish(f.result(), store, results, prog)
        except KeyboardInterrupt:
            # Ctrl-C or SIGTERM: stop the workers now rather than after their chunks (they hold
            # nothing to clean up; the finished chunks are on disk already). The pool then
            # fails every future itself (cancelling them too would race with that)
            procs = getattr(ex, "_processes", None) or {}
            for proc in list(procs.values()):
                proc.kill()
            raise
        except BaseException:
            for f in futs:
                f.cancel()
            raise


def prev_key(key: str) -> str | None:
    d, c = key.rsplit("-", 1)
    c = int(c)
    return None if c == 0 else f"{d}-{c - 1:04d}"


def run_dask(groups, results, store, prog, scheduler):
    """Run the chunks of ``groups`` not yet in ``results`` on a Dask scheduler (an address
    or a Client), chained chunks as chains of futures."""
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise ConfigError("--scheduler needs dask.distributed: pip install 'geardyn[dask]'") \
            from None
    own = not hasattr(scheduler, "submit")
    try:
        client = Client(scheduler, timeout="20s") if own else scheduler
    except (OSError, TimeoutError) as e:
        raise ConfigError(f"cannot reach the dask scheduler at {scheduler!r}: {e}") from None
    try:
        futures = []
        chained = groups[0][0].chained
        if not chained:
            for g in groups:
                for s in g:
                    if s.key not in results:
                        futures.append(client.submit(E.compute_chunk, s, None, pure=False))
        else:
            prev = {}  # by chain: the key less its chunk number (a sweep: the direction)
            for g in groups:
                for s in g:
                    chain = s.key.rsplit("-", 1)[0]
                    if s.key in results:
                        prev[chain] = results[s.key]
                        continue
                    f = client.submit(E.compute_chunk, s, prev.get(chain), pure=False)
                    prev[chain] = f
                    futures.append(f)
        for f in as_completed(futures):
            finish(f.result(), store, results, prog)
            f.release()
    finally:
        if own:
            client.close()
