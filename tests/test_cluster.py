"""`mopc run --scheduler`: a film drawn on a Dask cluster (a LocalCluster of
two worker processes on 127.0.0.1) is the film one process draws, also when a
worker is killed in the middle of it."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.conftest import SHORT_FILM, files, run_mopc

distributed = pytest.importorskip("distributed")

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"

FILM = SHORT_FILM


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=":0") as local, distributed.Client(local) as client:
        yield local.scheduler_address, client


def test_the_cluster_draws_the_same_bytes(cluster, film: Path):
    address, _ = cluster
    one = run_mopc("run", "film.mop", "-o", "one/", "--dump-state", "one.jsonl", "--jobs", "1", cwd=film)
    assert one.returncode == 0, one.stderr
    back = run_mopc("run", "film.mop", "-o", "back/", "--dump-state", "back.jsonl", "--scheduler", address, cwd=film)
    assert (back.returncode, back.stderr) == (0, "wrote back/ (40 frames)\nwrote back.jsonl (40 frames)\n")
    shared = run_mopc("run", "film.mop", "-o", "shared/", "--scheduler", address, "--shared-folder", cwd=film)
    assert (shared.returncode, shared.stderr) == (0, "wrote shared/ (40 frames)\n")
    assert files(film / "back") == files(film / "shared") == files(film / "one")
    assert (film / "back.jsonl").read_bytes() == (film / "one.jsonl").read_bytes()
    assert sorted(p.name for p in film.iterdir()) == ["back", "back.jsonl", "film.mop", "hand.body", "one",
                                                       "one.jsonl", "shared"]


def test_a_movie_from_the_cluster_is_the_movie_of_one_process(cluster, film: Path):
    """Its workers convert the frames to the encoder's planes, as local workers do."""
    address, _ = cluster
    one = run_mopc("run", "film.mop", "-o", "one.mp4", "--jobs", "1", cwd=film)
    back = run_mopc("run", "film.mop", "-o", "back.mp4", "--scheduler", address, cwd=film)
    assert (one.returncode, back.returncode, back.stderr) == (0, 0, "wrote back.mp4 (40 frames)\n")
    # The same frames in the same order into the same encoder: the same bytes.
    assert (film / "back.mp4").read_bytes() == (film / "one.mp4").read_bytes()


def test_the_scheduler_comes_from_the_environment(cluster, film: Path):
    address, _ = cluster
    env = {**os.environ, "MOPC_SCHEDULER": address}
    r = subprocess.run([sys.executable, "-m", "mop", "run", "film.mop", "--frames", "3:9", "-o", "out/"],
                       cwd=film, env=env, capture_output=True, text=True, timeout=120)
    assert (r.returncode, r.stderr) == (0, "wrote out/ (7 frames)\n")
    run_mopc("run", "film.mop", "--frames", "3:9", "-o", "one/", "--jobs", "1", cwd=film)
    assert files(film / "out") == files(film / "one")


def test_a_worker_killed_mid_render_is_made_good(cluster, tmp_path: Path):
    address, client = cluster
    shutil.copy(EXAMPLES / "hand.body", tmp_path)
    shutil.copy(EXAMPLES / "hand-minute.mop", tmp_path)
    film = ["hand-minute.mop", "--frames", "1:480", "--size", "320x240"]
    proc = subprocess.Popen([sys.executable, "-m", "mop", "run", *film, "-o", "out/", "--scheduler", address],
                            cwd=tmp_path, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            parts = [p for p in tmp_path.iterdir() if p.name.startswith(".out.") and p.name.endswith(".part")]
            if parts and len(list(parts[0].glob("frame_*.png"))) >= 10:
                break
            time.sleep(0.02)
        else:
            pytest.fail("no frames came from the cluster in two minutes")
        pids = client.run(os.getpid)
        os.kill(next(iter(pids.values())), signal.SIGKILL)
        killed_while_running = proc.poll() is None
        _, err = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert killed_while_running
    assert proc.returncode == 0, err
    # Dask's client says, in its own log lines, that it sends the lost frames elsewhere.
    *said, last = err.splitlines()
    assert last == "wrote out/ (480 frames)"
    assert all("distributed" in line and "rescheduling" in line for line in said), err
    one = run_mopc("run", *film, "-o", "one/", "--jobs", "1", cwd=tmp_path)
    assert one.returncode == 0, one.stderr
    assert files(tmp_path / "out") == files(tmp_path / "one")
    client.wait_for_workers(2, timeout=60)  # the nanny starts the killed one again, for the next test


def test_without_dask_the_scheduler_says_what_to_install(film: Path):
    code = ("import sys; sys.modules['distributed'] = None; from mop.cli import main; "
            "sys.exit(main(['run', 'film.mop', '-o', 'out/', '--scheduler', 'tcp://127.0.0.1:8786']))")
    r = subprocess.run([sys.executable, "-c", code], cwd=film, capture_output=True, text=True, timeout=120)
    assert (r.returncode, r.stderr) == (
        1, "error: --scheduler renders on a Dask cluster, and Dask is not installed: pip install 'mop-lang[cluster]'\n")
    assert not (film / "out").exists()


def test_shared_folder_needs_a_cluster_and_a_folder(film: Path):
    r = run_mopc("run", "film.mop", "-o", "out/", "--shared-folder", cwd=film)
    assert r.returncode == 1
    assert "--shared-folder lets the workers of a cluster (--scheduler) write the frames" in r.stderr
