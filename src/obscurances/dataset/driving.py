"""Driving workers: the pool of chunks, a worker in this process or as a Ray actor, and the loop
that hands a worker its chunks and the results to the sink.

A Ray worker can die mid-chunk: its process killed, out of memory, or its node gone from the
cluster. The samples it had not returned go back to the pool, in order, for whichever worker
takes them next (a new actor started in its place, or another worker when the cluster has no
room for one), so a lost node costs time, not samples. A sample is only ever written by the
driver, once, when a worker returns it; the sample a worker was making when it died is made
again from its inputs, so its bytes are those of a clean run. A sample whose worker dies
:data:`MAX_DEATHS` times is failed with the reason (it may be what kills them).
"""

from __future__ import annotations

import threading

from ..errors import ObscuranceError
from .keys import code_version
from .plan import Planned

#: Deaths of a worker while making one sample (or loading its model) before it is failed.
MAX_DEATHS = 2
#: Seconds a new Ray worker may wait for a CPU of the cluster (and start) before the driver
#: gives up on it; its chunks go to the other workers. Bounds every wait on a shrunk cluster.
START_TIMEOUT_S = 120.0


class WorkerDied(Exception):
    """The worker's process died; ``left``: the samples it took and did not return."""

    def __init__(self, reason: str, left: list[Planned] | None = None):
        super().__init__(reason)
        self.left = left


class NoRoom(Exception):
    """A new Ray worker could not start within :data:`START_TIMEOUT_S`."""


class LocalWorker:
    """A SampleWorker in this process: a submitted call runs when its result is asked for."""

    def __init__(self, worker):
        self.worker = worker

    def submit(self, method: str, *args):
        return lambda: getattr(self.worker, method)(*args)

    def result(self, handle):
        return handle()

    def call(self, method: str, *args):
        return getattr(self.worker, method)(*args)

    def restart(self) -> None:  # pragma: no cover - a local worker dies with the driver
        raise AssertionError

    def close(self) -> None:
        self.worker.close()


class RayWorker:
    """A SampleWorker as a Ray actor; a dead actor is a :class:`WorkerDied` for the call."""

    def __init__(self, ray, actor_class, threads: int):
        self.ray, self.actor_class, self.threads = ray, actor_class, threads
        self.actor = self._start()

    def _start(self):
        actor = self.actor_class.remote(self.threads, own_process=True)
        try:
            theirs = self.ray.get(actor.code_version.remote(), timeout=START_TIMEOUT_S)
        except self.ray.exceptions.GetTimeoutError:
            self.ray.kill(actor)
            raise NoRoom from None
        except self.ray.exceptions.RayError as exc:  # e.g. Ray's out-of-memory killer
            raise ObscuranceError(
                f"a Ray worker could not start ({first_sentence(exc)})",
                "see the Ray logs (/tmp/ray/session_latest/logs), or run with fewer --workers",
            ) from None
        ours = code_version()
        if theirs != ours:
            raise ObscuranceError(
                f"a Ray worker runs obscurances {theirs}, this driver {ours}",
                "install the same version on every node",
            )
        return actor

    def submit(self, method: str, *args):
        return getattr(self.actor, method).remote(*args)

    def result(self, handle):
        try:
            return self.ray.get(handle)
        except self.ray.exceptions.RayError as exc:  # the process died: killed, OOM, node lost
            raise WorkerDied(first_sentence(exc)) from None

    def call(self, method: str, *args):
        return self.result(self.submit(method, *args))

    def restart(self) -> None:
        """A new actor in place of a dead one; :class:`NoRoom` if none can start."""
        self.ray.kill(self.actor)
        self.actor = None
        self.actor = self._start()

    def close(self) -> None:
        if self.actor is None:
            return
        try:
            self.call("close")
        except WorkerDied:
            pass
        self.ray.kill(self.actor)


def first_sentence(exc: BaseException) -> str:
    return " ".join(str(exc).split()).split(". ")[0].rstrip(".")


class ChunkPool:
    """The chunks left, handed out so that a worker keeps to the model it has loaded: the next
    chunk of its model, else the first model no worker has taken, else the model with the most
    chunks left (so workers end together). Reading a model can cost more than a sample (a large
    file through trimesh), and every worker that takes one of its chunks reads it."""

    def __init__(self, groups: list[list[Planned]]):
        self.left: dict[str, list[list[Planned]]] = {}
        for chunk in groups:
            self.left.setdefault(chunk[0].model["id"], []).append(chunk)
        self.taken: set[str] = set()
        self.deaths: dict[str, int] = {}  # sample key -> deaths of workers making it
        self.lock = threading.Lock()

    def take(self, current: str | None) -> list[Planned] | None:
        with self.lock:
            if not self.left.get(current):
                fresh = [m for m, c in self.left.items() if c and m not in self.taken]
                busy = sorted(
                    (m for m, c in self.left.items() if c), key=lambda m: -len(self.left[m])
                )
                current = (fresh or busy or [None])[0]
            if current is None:
                return None
            self.taken.add(current)
            return self.left[current].pop(0)

    def give_back(self, samples: list[Planned]) -> Planned | None:
        """A dead worker's samples back at the front of their model's chunks; the first of them
        (the one it was making) is returned instead when it has cost :data:`MAX_DEATHS`."""
        if not samples:
            return None
        with self.lock:
            first = samples[0]
            self.deaths[first.key] = self.deaths.get(first.key, 0) + 1
            doomed = self.deaths[first.key] >= MAX_DEATHS
            rest = samples[1:] if doomed else samples
            if rest:
                self.left.setdefault(first.model["id"], []).insert(0, rest)
            return first if doomed else None

    def drain(self) -> list[Planned]:
        """The samples no worker took (every worker was lost)."""
        with self.lock:
            out = [p for chunks in self.left.values() for chunk in chunks for p in chunk]
            self.left.clear()
            return out


def drive(worker, pool: ChunkPool, sink, stop: threading.Event, failed_models=None) -> None:
    """Run chunks from ``pool`` on ``worker`` until none is left (or no new worker can start in
    a dead one's place: the others take its chunks)."""
    failed_models = {} if failed_models is None else failed_models
    current = None
    try:
        while not stop.is_set():
            chunk = pool.take(current)
            if chunk is None:
                return
            model = chunk[0].model
            current = model["id"]
            try:
                reason = failed_models.get(model["id"])
                if reason is None:
                    reason = _load(worker, model, chunk)
                    if reason:
                        failed_models[model["id"]] = reason
                if reason:
                    for p in chunk:
                        sink.deliver(p, {"status": "failed", "reason": reason}, None)
                else:
                    _run_chunk(worker, chunk, sink, stop)
            except WorkerDied as exc:
                doomed = pool.give_back(exc.left or [])
                sink.note_death()
                if doomed is not None:
                    why = f"its worker died {MAX_DEATHS} times making it ({exc})"
                    sink.deliver(doomed, {"status": "failed", "reason": why}, None)
                current = None
                try:
                    worker.restart()
                except NoRoom:
                    return
    finally:
        worker.close()


def _load(worker, model: dict, chunk: list[Planned]) -> str | None:
    try:
        return worker.call("load", model)
    except WorkerDied as exc:
        raise WorkerDied(f"{exc}, loading the model", chunk) from None


def _run_chunk(worker, chunk: list[Planned], sink, stop) -> None:
    """The chunk's samples, all submitted at once so that a Ray worker never waits for the
    driver between two; results are taken in order. A worker that dies raises
    :class:`WorkerDied` with the samples it has not returned."""
    handles = [(p, worker.submit("sample", p.job)) for p in chunk]
    for i, (p, handle) in enumerate(handles):
        if stop.is_set():
            return
        try:
            fields, data = worker.result(handle)
        except WorkerDied as exc:
            raise WorkerDied(str(exc), [q for q, _ in handles[i:]]) from None
        sink.deliver(p, fields, data)
