"""A real Dask cluster on loopback for the executor and sweep tests: one ``dask scheduler``
and two ``dask worker`` processes (one thread each, no nanny, so a killed worker stays
dead), started and stopped by the fixture."""

import json
import os
import subprocess
import sys
import time

import pytest


def require_dask():
    """Skip, showing why, when Dask is missing; under CI=true (CI installs the dask extra) fail."""
    try:
        import distributed  # noqa: F401
    except ImportError:
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail("dask[distributed] is part of CI (the dask extra) but is not installed")
        pytest.skip("dask[distributed] is not installed: pip install -e '.[dask]'")


class LoopbackCluster:
    def __init__(self, tmp_path, n_workers: int = 2):
        self.file = tmp_path / "scheduler.json"
        self.procs: list[subprocess.Popen] = []
        self.workers: list[subprocess.Popen] = []
        logs = tmp_path / "dask-logs"
        logs.mkdir()
        self._logs = logs

        def start(module, args, name):
            log = open(logs / f"{name}.log", "w")
            self._files.append(log)
            p = subprocess.Popen([sys.executable, "-m", f"distributed.cli.{module}", *args], stdout=log, stderr=log)
            self.procs.append(p)
            return p

        self._files = []
        scheduler = ["--host", "127.0.0.1", "--port", "0", "--no-dashboard", "--scheduler-file", str(self.file)]
        start("dask_scheduler", scheduler, "scheduler")
        deadline = time.monotonic() + 60
        while not self.file.exists() or not self.file.read_text().strip():
            if time.monotonic() > deadline:
                raise RuntimeError(f"dask scheduler did not start: {self.log('scheduler')}")
            time.sleep(0.05)
        self.address = json.loads(self.file.read_text())["address"]
        for i in range(n_workers):
            worker = [self.address, "--nthreads", "1", "--no-nanny", "--no-dashboard", "--host", "127.0.0.1"]
            self.workers.append(start("dask_worker", [*worker, "--name", f"w{i}"], f"w{i}"))
        from distributed import Client

        with Client(self.address, timeout=60) as client:
            client.wait_for_workers(n_workers, timeout=120)

    def log(self, name: str) -> str:
        path = self._logs / f"{name}.log"
        return path.read_text()[-3000:] if path.exists() else ""

    def stop(self) -> None:
        """Shut the cluster down through its scheduler; kill whatever is left after 10 s."""
        from distributed import Client

        try:
            with Client(self.address, timeout=10) as client:
                client.shutdown()
        except OSError:
            pass
        for p in self.procs:
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        for f in self._files:
            f.close()


@pytest.fixture
def dask_installed():
    """Dask distributed is importable (else skip, or fail under CI=true)."""
    require_dask()


@pytest.fixture(scope="session")
def dask_cluster(tmp_path_factory):
    """One loopback cluster for the tests that leave it as they found it."""
    require_dask()
    cluster = LoopbackCluster(tmp_path_factory.mktemp("dask"))
    try:
        yield cluster
    finally:
        cluster.stop()


@pytest.fixture
def own_dask_cluster(tmp_path):
    """A loopback cluster of its own, for a test that kills one of its workers."""
    require_dask()
    cluster = LoopbackCluster(tmp_path)
    try:
        yield cluster
    finally:
        cluster.stop()
