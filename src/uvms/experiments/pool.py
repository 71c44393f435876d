"""Local process pools of the sweeps and the pool replays (uvms.experiments.sweep, replay)."""

from __future__ import annotations

import multiprocessing
import os
import threading
import time
from concurrent.futures import ProcessPoolExecutor

from uvms.errors import ConfigError

#: the most local worker processes any command (``--workers``) or sweep starts: 1..MAX_WORKERS
MAX_WORKERS = 256


def check_workers(workers, arg: str = "workers") -> int:
    """``workers`` when it is a whole number from 1 to :data:`MAX_WORKERS`, else a
    :class:`uvms.ConfigError` naming ``arg``: the one rule of every command's ``--workers`` and of
    the library's ``workers`` arguments."""
    if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= MAX_WORKERS:
        raise ConfigError(f"{arg}: expected a whole number from 1 to {MAX_WORKERS}, got {workers!r}")
    return workers


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:  # a killed parent not yet reaped by its own parent is a zombie: dead for our purpose
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except (OSError, IndexError):
        return True


def _worker_init(parent_pid: int) -> None:
    """Pool worker setup: leave Ctrl-C to the parent process, and exit when it disappears (a
    forkserver worker is the forkserver's child, so its parent pid says nothing)."""
    import signal
    import warnings

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # the sweep said which runs ask more than the feasible force, once, before starting
    warnings.filterwarnings("ignore", message="force_des: .* is above the largest force")

    def watchdog():
        while _pid_alive(parent_pid):
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watchdog, name="uvms-pool-watchdog", daemon=True).start()


def process_pool(workers: int) -> ProcessPoolExecutor:
    """A pool of ``workers`` processes (forkserver where there is one) whose workers leave Ctrl-C
    to this process and exit when it disappears."""
    # forkserver: no fork of a process that holds threads (tqdm, dask, numba), cheaper than spawn
    ctx: multiprocessing.context.BaseContext
    if "forkserver" in multiprocessing.get_all_start_methods():
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(["uvms", "pandas"])
    else:  # Windows
        ctx = multiprocessing.get_context("spawn")
    return ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_worker_init, initargs=(os.getpid(),))


def kill_pool(pool: ProcessPoolExecutor) -> None:
    """Stop a pool now: cancel what has not started, terminate its workers."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        try:
            p.terminate()
        except Exception:  # noqa: BLE001
            pass
