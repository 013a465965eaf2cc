"""Where a study's tasks run: here in turn, on a process pool, or on a Dask cluster (a local one,
or a ``tcp://HOST:PORT`` scheduler checked before any work). Used by the sweep; any study that maps
independent tasks can use :func:`scheduler_client` and :func:`map_tasks`.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from typing import TYPE_CHECKING, Any

from magfin.core.errors import MagfinError, check_finite
from magfin.core.progress import ProgressCallback, report
from magfin.core.workers import die_with_parent

if TYPE_CHECKING:
    from concurrent.futures import ProcessPoolExecutor

_SCHEDULERS = "auto, processes, local, dask or tcp://HOST:PORT"


#: Seconds one design's per-design quantities take in this process (measured on the paper's
#: design on this 2-core machine: a PID run 0.74 s, the turns' runs 1.16 s, equilibria,
#: frequencies and a backbone a few ms); final states are not counted: the compiled kernel
#: already runs on every core's numba thread here.
POINT_SECONDS: dict[str, float] = {"equilibria": 0.01, "frequency": 0.01, "backbone": 0.01,
                                   "control": 0.75, "turns": 1.2}

#: ``auto`` takes a process pool only when the per-design work it would spread over the cores is
#: estimated at this many seconds or more: the pool's start (spawning, imports, the kernel from
#: numba's cache) took 1.9-3.2 s here, and with 2 workers a pool pays only for work of twice that,
#: so below it the sweep stays in this process and ``auto`` is never slower than ``local``.
AUTO_POOL_SECONDS = 8.0


def point_seconds(n_designs: int, quantities: Sequence[str]) -> float:
    """Estimated seconds (this process) of the per-design work of ``n_designs`` designs.

    Parameters
    ----------
    n_designs : int
        Designs in the sweep.
    quantities : sequence of str
        The quantity groups asked for (:data:`POINT_SECONDS`; ``control`` is counted once
        within ``turns``).

    Returns
    -------
    float, s
        ``n_designs`` times the per-design seconds of the groups.
    """
    groups = set(quantities)
    per = sum(POINT_SECONDS.get(q, 0.0) for q in groups - ({"control"} if "turns" in groups
                                                            else set()))
    return float(n_designs) * per


def choose_scheduler(scheduler: str, n_designs: int, quantities: Sequence[str], *,
                     cores: int | None = None) -> str:
    """The scheduler ``auto`` stands for: ``processes`` when there are 2 cores or more
    (``cores``, default ``os.cpu_count()``) and the per-design work (:func:`point_seconds`) is
    at least :data:`AUTO_POOL_SECONDS`, else ``local``; any other name as given.

    Parameters
    ----------
    scheduler : str
        The ``--scheduler`` asked for.
    n_designs : int
        Designs in the sweep.
    quantities : sequence of str
        The quantity groups asked for.
    cores : int or None
        Cores available; None: ``os.cpu_count()``.

    Returns
    -------
    str
        ``"processes"`` or ``"local"`` for ``auto``, else ``scheduler``.
    """
    if scheduler != "auto":
        return scheduler
    n_cores = (os.cpu_count() or 1) if cores is None else cores
    big = point_seconds(n_designs, quantities) >= AUTO_POOL_SECONDS
    return "processes" if n_cores >= 2 and big else "local"


class _Counter:
    def __init__(self, progress: ProgressCallback | None, total: int,
                 label: str = "tasks") -> None:
        self.progress, self.total, self.done, self.label = progress, total, 0, label

    def tick(self) -> None:
        self.done += 1
        report(self.progress, self.done, self.total, self.label)


def _workers(client: Any) -> int:
    """Tasks that run at once on ``client`` (1 here)."""
    if client is None:
        return 1
    from concurrent.futures import Executor  # here: a sweep in this process needs no executor

    if isinstance(client, Executor):
        return int(getattr(client, "_max_workers", os.cpu_count() or 1))
    info = client.scheduler_info().get("workers", {})
    return max(1, sum(int(w.get("nthreads", 1)) for w in info.values()))


def map_tasks(fn: Callable[..., Any], args: list[tuple[Any, ...]], kwargs: dict[str, Any],
              client: Any, counter: _Counter | None = None) -> list[Any]:
    """``[fn(*a, **kwargs) for a in args]`` on ``client``, in order, ticking ``counter``.

    Parameters
    ----------
    fn : callable
        The task (picklable for a pool or a cluster).
    args : list of tuple
        Each task's positional arguments.
    kwargs : dict of str to object
        Keyword arguments common to every task.
    client : Executor, distributed.Client or None
        Where the tasks run (:func:`scheduler_client`); None: here, in turn.
    counter : _Counter or None
        Ticked once per finished task (for ``progress``); None: a silent one.

    Returns
    -------
    list
        The tasks' results, in the order of ``args``.
    """
    if counter is None:
        counter = _Counter(None, len(args))
    if not args:
        return []
    if client is None:
        out = []
        for a in args:
            out.append(fn(*a, **kwargs))
            counter.tick()
        return out
    from concurrent.futures import Executor, as_completed

    if isinstance(client, Executor):
        futures = [client.submit(fn, *a, **kwargs) for a in args]
        for _ in as_completed(futures):
            counter.tick()
        return [f.result() for f in futures]
    futures = client.map(fn, *zip(*args, strict=True), pure=False, **kwargs)
    from distributed import as_completed as dask_completed
    for _ in dask_completed(futures):
        counter.tick()
    return list(client.gather(futures))


def process_pool(workers: int | None = None) -> ProcessPoolExecutor:
    """A pool of ``workers`` (default: all cores) spawned processes that die with this one.

    Spawned, not forked: a fork of a process whose numba threads are running can deadlock.

    Parameters
    ----------
    workers : int or None
        Worker processes, >= 1; None: ``os.cpu_count()``.

    Returns
    -------
    ProcessPoolExecutor
        The pool (the caller shuts it down).
    """
    n = (os.cpu_count() or 1) if workers is None else workers
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise MagfinError("workers", workers, "an integer >= 1")
    import multiprocessing  # with concurrent.futures.process: only for a pool
    from concurrent.futures import ProcessPoolExecutor

    return ProcessPoolExecutor(max_workers=n, mp_context=multiprocessing.get_context("spawn"),
                               initializer=die_with_parent, initargs=(os.getpid(),))


#: Seconds to wait for a ``tcp://`` scheduler to accept a connection (``--connect-timeout``).
DEFAULT_CONNECT_TIMEOUT = 5.0


_ADDRESS = "tcp://HOST:PORT with a host name or address and a port 1-65535, e.g. " \
           "tcp://127.0.0.1:8786 (an IPv6 address in brackets: tcp://[::1]:8786)"


def parse_scheduler_address(address: str, *, option: str = "--scheduler") -> tuple[str, int]:
    """``tcp://HOST:PORT`` -> (HOST, PORT); MagfinError naming ``option`` for anything else
    (no host, no port, a port out of range, a path after it).

    Parameters
    ----------
    address : str
        ``tcp://HOST:PORT`` (an IPv6 host in brackets).
    option : str
        The option named in messages.

    Returns
    -------
    host : str
        The host name or address (without brackets).
    port : int
        The port, 1-65535.
    """
    text = str(address)
    rest = text[len("tcp://"):] if text.startswith("tcp://") else None
    if rest is None:
        raise MagfinError(option, text, _ADDRESS)
    if rest.startswith("["):
        host, sep, tail = rest[1:].partition("]")
        if not sep or not tail.startswith(":"):
            raise MagfinError(option, text, f"{_ADDRESS} (the port is missing)")
        port_text = tail[1:]
    else:
        host, sep, port_text = rest.rpartition(":")
        if not sep:
            raise MagfinError(option, text, f"{_ADDRESS} (the port is missing)")
        if ":" in host:
            raise MagfinError(option, text, f"{_ADDRESS} (an IPv6 address needs brackets)")
    if not host.strip() or any(c.isspace() or c in "/@?#[]" for c in host):
        raise MagfinError(option, text, f"{_ADDRESS} (the host is missing or malformed)")
    if not port_text.isascii() or not port_text.isdigit() or not 1 <= int(port_text) <= 65535:
        raise MagfinError(option, text, f"{_ADDRESS} (the port must be a number 1-65535)")
    return host, int(port_text)


def check_scheduler_reachable(address: str, timeout: float = DEFAULT_CONNECT_TIMEOUT, *,
                              option: str = "--scheduler") -> tuple[str, int]:
    """Refuse, at once, a ``tcp://`` scheduler that cannot be reached: a host name that does not
    resolve, a refused connection (nothing listens there), or no answer within ``timeout`` (s).

    Parameters
    ----------
    address : str
        ``tcp://HOST:PORT``.
    timeout : float, s
        Time to wait for the connection (``--connect-timeout``), > 0.
    option : str
        The option to name in messages.

    Returns
    -------
    tuple of (str, int)
        (host, port).
    """
    import socket

    timeout = check_finite("--connect-timeout", timeout, positive=True, unit="s")
    host, port = parse_scheduler_address(address, option=option)
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
    except (socket.gaierror, UnicodeError) as exc:
        why = getattr(exc, "strerror", None) or str(exc) or type(exc).__name__
        raise MagfinError(option, address, f"a scheduler whose host resolves ({host}: "
                          f"{why})") from None
    reason = "no address to connect to"
    for family, socktype, proto, _, sockaddr in infos:
        try:
            with socket.socket(family, socktype, proto) as sock:
                sock.settimeout(timeout)
                sock.connect(sockaddr)
            return host, port
        except ConnectionRefusedError:
            reason = "connection refused: nothing listens there"
        except TimeoutError:
            reason = f"no answer within --connect-timeout = {timeout:g} s"
        except OSError as exc:
            reason = exc.strerror or str(exc)
    where = f"[{host}]:{port}" if ":" in host else f"{host}:{port}"
    raise MagfinError(option, address, f"a running Dask scheduler at {where} ({reason})")


def check_scheduler(scheduler: str | None, *, option: str = "--scheduler") -> None:
    """Refuse, before any work, a ``--scheduler`` that is not one of :data:`_SCHEDULERS`' forms
    (a ``tcp://`` address is parsed, not yet reached).

    Parameters
    ----------
    scheduler : str or None
        The ``--scheduler`` value; None: the default (here).
    option : str
        The option named in messages.
    """
    if scheduler in (None, "auto", "local", "processes", "dask"):
        return
    if not str(scheduler).startswith("tcp://"):
        raise MagfinError(option, scheduler, _SCHEDULERS)
    parse_scheduler_address(str(scheduler), option=option)


def _distributed(scheduler: str) -> Any:
    try:
        import distributed
    except ImportError:
        raise MagfinError("--scheduler", scheduler, "processes or local: dask.distributed is "
                          "not installed (pip install distributed)") from None
    return distributed


@contextmanager
def scheduler_client(scheduler: str | None,
                     connect_timeout: float = DEFAULT_CONNECT_TIMEOUT) -> Iterator[Any]:
    """The executor or Dask client for ``--scheduler``, closed (with what it started) on exit.

    ``"processes"``: :func:`process_pool` on all cores (each task runs the serial kernel).
    ``None``, ``"local"`` or ``"auto"`` (which :func:`choose_scheduler` resolves first where
    the work decides): None, the work runs in this process (the sweep on all numba threads).
    ``"dask"``: a ``distributed.LocalCluster`` of one single-threaded worker process per core.
    ``"tcp://HOST:PORT"``: a client of that existing cluster (left running); an address that
    does not resolve or refuses the connection fails at once, one that does not answer after
    ``connect_timeout`` seconds (:func:`check_scheduler_reachable`).

    Parameters
    ----------
    scheduler : str or None
        The ``--scheduler`` value (one of :data:`_SCHEDULERS`' forms).
    connect_timeout : float, s
        Time to wait for a ``tcp://`` scheduler to accept the connection, > 0.

    Yields
    ------
    ProcessPoolExecutor, distributed.Client or None
        Where :func:`map_tasks` runs the tasks; None: in this process.
    """
    check_scheduler(scheduler)
    if scheduler in (None, "local", "auto"):  # auto undecided (the sweep decides first): here
        yield None
        return
    if scheduler == "processes":
        pool = process_pool()
        try:
            yield pool
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
        return
    assert scheduler is not None
    if scheduler == "dask":
        distributed = _distributed(scheduler)
        with distributed.LocalCluster(n_workers=os.cpu_count() or 1, threads_per_worker=1,
                                      dashboard_address=None) as cluster, \
                distributed.Client(cluster) as client:
            yield client
        return
    check_scheduler_reachable(scheduler, connect_timeout)
    distributed = _distributed(scheduler)
    with distributed.Client(scheduler, timeout=connect_timeout) as client:
        yield client
