"""The study's episodes on a running Dask cluster (`trisar ablation --dask-scheduler`).

Only the scheduling differs from the local pool: each Dask worker runs episodes through the
same `worker.run_job` on one long-lived fleet of its own (name and MAVLink port block from
`runner.worker_slot`, Zenoh endpoint from the stack), kept by a worker plugin that closes it when
the worker leaves or the study ends. An episode is a task whose result is the answer and the
episode's files (record, trajectories), written by run_job into the worker's scratch directory;
the client writes them into DIR/episodes/.tmp-NAME and renames the directory into place, as the
local worker does, so no filesystem is shared. A worker lost mid-episode makes the scheduler run
that task again elsewhere. A reset fleet flies a seed bit for bit like a fresh one, so which
worker flies which episode does not change any result. Needs the `dask` extra.
"""

from __future__ import annotations

import contextlib
import logging
import os
import shutil
import threading
import time
import uuid
from pathlib import Path
from typing import Any

from trisar_gcs.backends import BACKENDS
from trisar_gcs.experiments.errors import StudyError
from trisar_gcs.experiments.failures import clear_failure, record_failure
from trisar_gcs.experiments.progress import ProgressBar
from trisar_gcs.experiments.runner import StudyConfig, job_message, worker_slot
from trisar_gcs.experiments.seeds import EpisodeJob
from trisar_gcs.experiments.worker import EPISODES_DIR, TMP_PREFIX
from trisar_gcs.mission.scenario import Scenario, load_scenario

try:
    from distributed import Client, WorkerPlugin, get_worker, wait
except ImportError:  # the dask extra is not installed: DaskPool says so
    Client = None  # type: ignore[assignment,misc]
    WorkerPlugin = object  # type: ignore[assignment,misc]

logger = logging.getLogger(__name__)

IDLE_CLOSE_S = 60.0  # a fleet with no episode for this long closes (its client was killed)
EpisodeFiles = dict[str, bytes]  # path inside the episode directory -> content


class StudyFleetsPlugin(WorkerPlugin):  # type: ignore[misc,valid-type]
    """One study's long-lived fleet on one Dask worker, opened at its first episode."""

    def __init__(
        self,
        scenario: Scenario,
        backend: str,
        token: str,
        n_agents: int,
        idle_close_s: float = IDLE_CLOSE_S,
    ) -> None:
        self.scenario, self.backend, self.token, self.n_agents = scenario, backend, token, n_agents
        self.idle_close_s = idle_close_s
        self._fleets: Any = None

    def setup(self, worker: Any) -> None:
        """Prepare the worker's scratch directory; the fleet waits for the first episode."""
        self._lock = threading.Lock()  # one episode at a time, whatever --nthreads says
        self._scratch = Path(worker.local_directory) / f"trisar-study-{self.token}"
        (self._scratch / EPISODES_DIR).mkdir(parents=True, exist_ok=True)
        self._index = int(worker.port)  # unique among the workers of one host
        self._retired = False
        self._idle: threading.Timer | None = None

    def teardown(self, worker: Any) -> None:
        """Close the fleet now, or, mid-episode, as soon as that episode ends (never blocks)."""
        self._retired = True
        if self._lock.acquire(blocking=False):
            try:
                self._close()
            finally:
                self._lock.release()

    def _close(self) -> None:
        """Stop the fleet (drone processes, sessions) and drop the scratch directory."""
        self._close_fleet()
        shutil.rmtree(self._scratch, ignore_errors=True)

    def _close_fleet(self) -> None:
        if self._idle is not None:
            self._idle.cancel()
        if self._fleets is not None:
            self._fleets.close()
            self._fleets = None

    def _close_if_idle(self) -> None:
        """No episode came for a while: the client is gone, so free the drones (a next
        episode would start a fresh fleet)."""
        if self._lock.acquire(blocking=False):
            try:
                if self._fleets is not None:
                    logger.warning("no episode for %.0f s: closing the fleet", self.idle_close_s)
                    self._close_fleet()
            finally:
                self._lock.release()

    def run(self, job: dict[str, Any]) -> tuple[dict[str, Any], EpisodeFiles]:
        """Run one episode through run_job; return its answer and its files."""
        with self._lock:
            if self._idle is not None:
                self._idle.cancel()
            try:
                return self._run(job)
            finally:
                if self._retired:  # the study ended or the worker is leaving mid-episode
                    self._close()
                else:
                    self._idle = threading.Timer(self.idle_close_s, self._close_if_idle)
                    self._idle.daemon = True
                    self._idle.start()

    def _run(self, job: dict[str, Any]) -> tuple[dict[str, Any], EpisodeFiles]:
        from trisar_gcs.experiments.worker import run_job

        if self._fleets is None:
            log_dir = self._scratch.with_name(f"{self._scratch.name}-logs")  # outlives the study
            log_dir.mkdir(exist_ok=True)
            slot = worker_slot(self.token, self._index, self.n_agents, log_dir, set())
            study_fleets = BACKENDS[self.backend].study_fleets
            assert study_fleets is not None  # the parser offers study backends only
            self._fleets = study_fleets(self.scenario, slot)
        answer = run_job(job, self.scenario, self._fleets, self.backend, self._scratch)
        done = self._scratch / EPISODES_DIR / str(job["name"])
        files = {}
        if answer["ok"]:
            files = {p.name: p.read_bytes() for p in sorted(done.iterdir()) if p.is_file()}
        shutil.rmtree(done, ignore_errors=True)
        return answer, files


def run_on_worker(job: dict[str, Any], plugin_name: str) -> tuple[dict[str, Any], EpisodeFiles]:
    """The task: this worker's plugin runs the episode."""
    return get_worker().plugins[plugin_name].run(job)


def place_episode(out_dir: Path, name: str, files: EpisodeFiles) -> None:
    """Write an episode's files into a temp dir, then rename it into place (all or nothing)."""
    episodes = out_dir / EPISODES_DIR
    tmp = episodes / f"{TMP_PREFIX}{name}-{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir()
    for rel, data in files.items():
        (tmp / rel).write_bytes(data)
    os.rename(tmp, episodes / name)


class DaskPool:
    """Submits every job to the cluster and records each result as it arrives."""

    def __init__(
        self, config: StudyConfig, todo: list[EpisodeJob], bar: ProgressBar, on_done: Any
    ) -> None:
        if Client is None:
            raise StudyError(
                "--dask-scheduler needs dask and distributed: pip install 'trisar-sitl[dask]'"
            )
        self._config, self._todo, self._bar, self._on_done = config, todo, bar, on_done
        self.ran, self.failed = 0, []  # type: ignore[var-annotated]

    def _connect(self) -> Any:
        address = self._config.dask_scheduler
        try:
            return Client(address)  # connect/reconnect wait: distributed.comm.timeouts.connect
        except (OSError, TimeoutError) as exc:
            raise StudyError(f"cannot reach the Dask scheduler at {address}: {exc}") from None

    def _record(self, job: EpisodeJob, answer: dict[str, Any], files: EpisodeFiles) -> None:
        if answer["ok"]:
            place_episode(self._config.out_dir, job.name, files)
            clear_failure(self._config.out_dir, job.name)
            self.ran += 1
            self._on_done()
        else:
            logger.warning("episode %s failed: %s", job.name, answer["error"])
            record_failure(self._config.out_dir, job.name, str(answer["error"]))
            self.failed.append(job.name)
        self._bar.advance(ok=bool(answer["ok"]))
        self._bar.draw()

    def _collect(self, futures: dict[Any, EpisodeJob], left: set[str]) -> None:
        """Record results as they come; stop if none came for longer than an episode may take."""
        backend = BACKENDS[self._config.backend]
        stall_s = backend.ready_timeout_s + backend.episode_timeout_s  # fleet start + one episode
        pending, last = set(futures), time.monotonic()
        while pending:
            try:
                done, pending = wait(pending, timeout=1.0, return_when="FIRST_COMPLETED")
            except TimeoutError:
                if time.monotonic() - last > stall_s:
                    raise StudyError(
                        f"no episode finished on the Dask cluster at {self._config.dask_scheduler} "
                        f"for {stall_s:.0f} s (no workers, or they hang: see their logs); "
                        "re-run the same command to resume"
                    ) from None
                self._bar.draw()
                continue
            for future in done:
                job = futures[future]
                answer, files = future.result()
                self._record(job, answer, files)
                left.discard(job.name)
            last = time.monotonic()

    def run(self) -> None:
        """Run every job on the cluster; a lost scheduler stops the study, resumable."""
        token = uuid.uuid4().hex[:6]
        plugin_name = f"trisar-study-{token}"
        scenario = load_scenario(self._config.scenario_path)
        _quiet_dask_logs()
        client = self._connect()
        left = {j.name for j in self._todo}
        try:
            plugin = StudyFleetsPlugin(scenario, self._config.backend, token, self._config.n_agents)
            client.register_plugin(plugin, name=plugin_name)
            futures = {
                client.submit(
                    run_on_worker, job_message(j), plugin_name, key=f"{j.name}-{token}", pure=False
                ): j
                for j in self._todo
            }
            self._collect(futures, left)
        except Exception as exc:
            if not _scheduler_gone(client):
                raise
            raise StudyError(
                f"lost the Dask scheduler at {self._config.dask_scheduler} "
                f"({type(exc).__name__}); {len(left)} episodes not run, "
                "every finished one is kept: re-run the same command to resume"
            ) from None
        finally:  # also on Ctrl-C: no fleet is left running on the workers
            if client.status == "running":
                with contextlib.suppress(Exception):
                    client.unregister_worker_plugin(plugin_name)
            client.close(timeout=5)


def _scheduler_gone(client: Any) -> bool:
    """True when the client can no longer talk to its scheduler."""
    try:
        client.run_on_scheduler(time.monotonic)
    except Exception:  # any failure to reach it means gone, for the user
        return True
    return False


def _quiet_dask_logs() -> None:
    """Silence the client's own reconnect tracebacks: the study says in one line what failed."""
    for name in list(logging.root.manager.loggerDict):
        if name == "distributed" or name.startswith("distributed."):
            logging.getLogger(name).setLevel(logging.CRITICAL)
