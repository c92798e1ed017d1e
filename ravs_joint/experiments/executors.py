"""Where the runs of a bench grid execute: local processes on this host, or Ray tasks on this host
or a cluster (:func:`make_executor`). An executor only runs the jobs it is given; which are done,
their order, the rows and the progress are :func:`.bench.run_jobs`'s."""

from __future__ import annotations

import json
import os
import shutil
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

from ..errors import ConfigError
from .jobs import Job, row_from_run, run_job

EXECUTORS = ("local", "ray")


class LocalExecutor:
    """Jobs in ``n_jobs`` processes on this host (1 or None: in this process), each writing its
    own folder under the bench folder."""

    def __init__(self, n_jobs: int | None = 2) -> None:
        self.n_jobs = 2 if n_jobs is None else n_jobs

    def __enter__(self) -> "LocalExecutor":
        return self

    def __exit__(self, *exc: Any) -> None:
        pass

    def run(self, items: Sequence[tuple[int, Job]], root: Path) -> Iterable[tuple[int, dict[str, Any]]]:
        """``(k, row)`` of every ``(k, job)`` as each finishes."""
        if self.n_jobs <= 1:
            for k, job in items:
                yield k, run_job(job, root)
            return
        with ProcessPoolExecutor(self.n_jobs) as ex:
            futures = {ex.submit(run_job, job, root): k for k, job in items}
            for fut in as_completed(futures):
                yield futures[fut], fut.result()


def run_job_files(job: Job) -> dict[str, bytes]:
    """Run one job in a temporary folder and return its files (name to content): what a Ray task
    sends back to the driver, so the workers need no shared folder."""
    import tempfile
    with tempfile.TemporaryDirectory(prefix="ravs-job-") as tmp:
        final = Path(tmp) / job.rel_dir
        run_job(job, tmp)
        return {p.name: p.read_bytes() for p in sorted(final.iterdir()) if p.is_file()}


def place_files(job: Job, root: Path, files: Mapping[str, bytes]) -> dict[str, Any]:
    """Write a run's ``files`` into its folder under ``root`` (a ``.part`` folder renamed when
    complete, as :func:`run_job` does) and return its results.csv row, read from the file written."""
    final = root / job.rel_dir
    part = final.with_name(final.name + ".part")
    shutil.rmtree(part, ignore_errors=True)
    part.mkdir(parents=True)
    for name, data in files.items():
        (part / name).write_bytes(data)
    shutil.rmtree(final, ignore_errors=True)
    os.replace(part, final)
    return row_from_run(job, json.loads((final / "run.json").read_text()))


class RayExecutor:
    """Jobs as Ray tasks (one CPU each), their files sent back to the driver, which writes them
    into the bench folder: the workers need ravs-joint installed, not the bench folder.

    ``address``: a running cluster (``auto``: the one ``ray start`` made on this host, or
    ``RAY_ADDRESS``); None starts a local Ray with ``n_jobs`` CPUs (None: all of this host's) and
    shuts it down at the end (its workers at nice 0, not Ray's 15). With an address, ``n_jobs`` (if given) caps the tasks in flight. If
    Ray is already initialised in this process, that instance is used and left running.
    """

    def __init__(self, n_jobs: int | None = None, address: str | None = None) -> None:
        try:
            import ray
        except ImportError:
            raise ConfigError("--executor ray: Ray is not installed: pip install ravs-joint[cluster]") from None
        self.ray, self.n_jobs, self.address, self.started = ray, n_jobs, address, False

    def __enter__(self) -> "RayExecutor":
        ray = self.ray
        if not ray.is_initialized():
            import logging
            kw: dict[str, Any] = dict(include_dashboard=False, logging_level=logging.WARNING, log_to_driver=True)
            try:
                if self.address is None:
                    # workers at the driver's priority, as the local executor's processes are (Ray's
                    # default, nice 15, leaves them any other load's leftovers on a shared host)
                    ray.init(num_cpus=self.n_jobs or os.cpu_count(), _system_config={"worker_niceness": 0}, **kw)
                else:
                    ray.init(address=self.address, **kw)
            except ConnectionError as exc:
                raise ConfigError(f"--address {self.address}: cannot join a Ray cluster: {str(exc).splitlines()[0]}") from None
            self.started = True
        return self

    def __exit__(self, *exc: Any) -> None:
        if self.started:
            self.ray.shutdown()
            self.started = False

    def run(self, items: Sequence[tuple[int, Job]], root: Path) -> Iterable[tuple[int, dict[str, Any]]]:
        """``(k, row)`` of every ``(k, job)`` as each finishes; on an interrupt the pending tasks
        are cancelled after the results already back are written."""
        ray = self.ray
        task = ray.remote(num_cpus=1, max_retries=0)(run_job_files)
        cap = self.n_jobs if (self.address is not None and self.n_jobs) else len(items)
        queue, pending = list(items), {}
        try:
            while queue or pending:
                while queue and len(pending) < max(cap, 1):
                    k, job = queue.pop(0)
                    pending[task.remote(job)] = (k, job)
                ready, _ = ray.wait(list(pending), num_returns=1)
                for ref in ready:
                    k, job = pending.pop(ref)
                    yield k, place_files(job, root, ray.get(ref))
        except BaseException:               # an interrupt, a failed run, or the caller stopped reading
            ready, _ = ray.wait(list(pending), num_returns=len(pending), timeout=0) if pending else ([], [])
            for ref in ready:               # finished meanwhile: their files are kept, as the local executor's are
                k, job = pending.pop(ref)
                try:
                    place_files(job, root, ray.get(ref, timeout=0))
                except Exception:           # noqa: BLE001 - that task failed or was interrupted itself
                    pass
            for ref in pending:
                ray.cancel(ref, force=True)
            raise


def make_executor(name: str = "local", n_jobs: int | None = 2, address: str | None = None) -> LocalExecutor | RayExecutor:
    """The executor ``name`` (:data:`EXECUTORS`); ConfigError on another, or on ``address``
    without ``ray``."""
    if name == "local":
        if address is not None:
            raise ConfigError("--address: only with --executor ray")
        return LocalExecutor(n_jobs)
    if name == "ray":
        return RayExecutor(n_jobs, address)
    raise ConfigError(f"--executor: unknown executor '{name}' (known: {', '.join(EXECUTORS)})")
