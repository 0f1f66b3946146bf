"""`mopc run --jobs N`: a film drawn by worker processes is the film one
process draws, byte for byte, and stopping it leaves nothing behind."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from mop.runtime.parallel import cores
from tests.conftest import SHORT_FILM, files, run_mopc

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"

FILM = SHORT_FILM


def test_png_ids_and_dump_are_the_same_bytes(film: Path):
    one = run_mopc("run", "film.mop", "-o", "one/", "--ids", "ids1/", "--dump-state", "one.jsonl",
                   "--jobs", "1", cwd=film)
    two = run_mopc("run", "film.mop", "-o", "two/", "--ids", "ids2/", "--dump-state", "two.jsonl",
                   "--jobs", "2", cwd=film)
    assert one.returncode == two.returncode == 0, one.stderr + two.stderr
    assert two.stderr == one.stderr.replace("one", "two").replace("ids1", "ids2")
    pngs = files(film / "one")
    assert len([n for n in pngs if n.endswith(".png")]) == 40
    assert files(film / "two") == pngs
    assert files(film / "ids2") == files(film / "ids1")
    assert (film / "two.jsonl").read_bytes() == (film / "one.jsonl").read_bytes()


def test_workers_write_a_png_folder_s_frames_themselves_the_bytes_one_process_writes(film: Path):
    """With workers a plain PNG folder's frames are written by them, into
    the folder being filled, and replace the last render's whole. (A run
    stopped while they write leaves nothing: the signal tests below.)"""
    one = run_mopc("run", "film.mop", "-o", "one/", "--jobs", "1", cwd=film)
    assert one.returncode == 0, one.stderr
    for _ in range(2):  # the second replaces the first
        two = run_mopc("run", "film.mop", "-o", "two/", "--jobs", "2", "--frames", "3:", cwd=film)
        assert two.returncode == 0 and two.stderr == "wrote two/ (38 frames)\n", two.stderr
    assert files(film / "two", "frame_*") == {name: data for name, data in files(film / "one", "frame_*").items()
                                               if name not in ("frame_0001.png", "frame_0002.png")}
    assert sorted(p.name for p in (film / "two").iterdir() if not p.name.startswith("frame_")) == [".mopc-frames"]


def test_a_range_of_frames_on_three_workers(film: Path):
    one = run_mopc("run", "film.mop", "-o", "one/", "--frames", "5:31", "--jobs", "1", cwd=film)
    three = run_mopc("run", "film.mop", "-o", "three/", "--frames", "5:31", "--jobs", "3", cwd=film)
    assert one.returncode == three.returncode == 0, one.stderr + three.stderr
    assert three.stderr == "wrote three/ (27 frames)\n"
    assert files(film / "three") == files(film / "one")
    assert sorted(files(film / "three"))[0] == ".mopc-frames"


def test_a_movie_has_the_same_frames(film: Path):
    import av

    for jobs in ("1", "2"):
        r = run_mopc("run", "film.mop", "-o", f"film{jobs}.mp4", "--jobs", jobs, "--timings", cwd=film)
        assert r.returncode == 0, r.stderr
        assert ("workers" in r.stderr) == (jobs == "2")

    def decoded(path: Path) -> list[np.ndarray]:
        with av.open(str(path)) as container:
            return [f.to_ndarray(format="rgb24") for f in container.decode(video=0)]

    one, two = decoded(film / "film1.mp4"), decoded(film / "film2.mp4")
    assert len(one) == len(two) == 40
    assert all(np.array_equal(a, b) for a, b in zip(one, two))



def _workers_said(r: subprocess.CompletedProcess) -> int:
    """The workers --timings says drew the film (1: mopc itself)."""
    assert r.returncode == 0, r.stderr
    rows = [line.split() for line in r.stderr.splitlines() if line.startswith("workers ")]
    return int(rows[0][1]) if rows else 1


def test_by_default_a_short_film_is_drawn_in_mopc_and_a_long_one_by_a_worker_a_core(film: Path):
    """--jobs auto is the default: a film with too little to draw to repay
    starting workers (frames × pixels under AUTO_WORK) is drawn in mopc
    itself, whatever its length in frames; a larger one on every core."""
    from mop.runtime.parallel import AUTO_WORK

    assert 40 * 160 * 120 < AUTO_WORK <= 56 * 640 * 480
    assert _workers_said(run_mopc("run", "film.mop", "-o", "short/", "--timings", cwd=film)) == 1
    (film / "long.mop").write_text(FILM.replace("RESOLUTION 160, 120", "RESOLUTION 640, 480\nFRAMES 56"))
    assert _workers_said(run_mopc("run", "long.mop", "-o", "long/", "--timings", cwd=film)) == min(cores(), 3)
    assert _workers_said(run_mopc("run", "long.mop", "-o", "alone/", "--jobs", "1", "--timings", cwd=film)) == 1
    assert files(film / "long") == files(film / "alone")
    # --size counts, not the program's RESOLUTION
    r = run_mopc("run", "long.mop", "-o", "small/", "--size", "160x120", "--timings", cwd=film)
    assert _workers_said(r) == 1
    # A GIF is quantised and compressed in mopc, in order: workers would only draw it.
    assert _workers_said(run_mopc("run", "long.mop", "-o", "long.gif", "--timings", cwd=film)) == 1

# mopc as a program that already runs a thread of its own calls it: forking
# then could copy a lock that thread holds, so the workers are spawned, the way
# every system but Linux starts them.
THREADED_MOPC = """\
import sys, threading
from mop.runtime.parallel import start_method
threading.Thread(target=threading.Event().wait, daemon=True).start()
print(start_method(), file=sys.stderr)
from mop.cli import main
sys.exit(main(sys.argv[1:]))
"""


def test_spawned_workers_draw_the_same_bytes(film: Path):
    one = run_mopc("run", "film.mop", "-o", "one/", "--dump-state", "one.jsonl", "--jobs", "1", cwd=film)
    two = subprocess.run([sys.executable, "-c", THREADED_MOPC, "run", "film.mop", "-o", "two/",
                          "--dump-state", "two.jsonl", "--jobs", "2", "--timings"],
                         cwd=film, capture_output=True, text=True, timeout=120)
    assert one.returncode == two.returncode == 0, one.stderr + two.stderr
    assert two.stderr.startswith("spawn\nwrote two/ (40 frames)\n")
    assert two.stderr.splitlines()[-1] == "workers                     2"
    assert files(film / "two") == files(film / "one")
    assert (film / "two.jsonl").read_bytes() == (film / "one.jsonl").read_bytes()


def test_timings_add_up_the_workers(film: Path):
    r = run_mopc("run", "film.mop", "-o", "out/", "--jobs", "2", "--timings", cwd=film)
    assert r.returncode == 0, r.stderr
    rows = [line.split()[0] for line in r.stderr.splitlines()[1:]]
    assert rows == ["compile", "posing", "rendering", "encoding", "the", "total", "workers"]
    assert r.stderr.splitlines()[-1] == "workers                     2"


@pytest.mark.parametrize("value", ["0", "two", "-3"])
def test_a_bad_number_of_jobs_is_refused(film: Path, value: str):
    r = run_mopc("run", "film.mop", "-o", "out/", f"--jobs={value}", cwd=film)
    assert r.returncode == 2
    assert "--jobs: expected a number of worker processes from 1 to 1024, or auto" in r.stderr
    assert not (film / "out").exists()


def _children(pid: int) -> set[int]:
    found = set()
    for task in Path(f"/proc/{pid}/task").iterdir():
        children = (task / "children").read_text().split()
        found |= {int(c) for c in children}
    return found


def _rendering(tmp_path: Path) -> subprocess.Popen:
    """`mopc run --jobs 2` of the minute film into a folder, once its first
    frame is written. In a session of its own, as a terminal's foreground job:
    Ctrl-C reaches every process in it."""
    shutil.copy(EXAMPLES / "hand.body", tmp_path)
    shutil.copy(EXAMPLES / "hand-minute.mop", tmp_path)
    proc = subprocess.Popen([sys.executable, "-m", "mop", "run", "hand-minute.mop", "-o", "out/", "--jobs", "2"],
                            cwd=tmp_path, stderr=subprocess.PIPE, text=True, start_new_session=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        parts = [p for p in tmp_path.iterdir() if p.name.endswith(".part")]
        if parts and any(p.name.startswith("frame_") for p in parts[0].iterdir()):
            return proc
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    pytest.fail("no frame was written in two minutes")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_ctrl_c_stops_every_worker_and_leaves_nothing(tmp_path: Path):
    proc = _rendering(tmp_path)
    try:
        workers = _children(proc.pid)
        assert len(workers) >= 2
        os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130
    assert sorted(p.name for p in tmp_path.iterdir()) == ["hand-minute.mop", "hand.body"]
    assert "Traceback" not in err
    time.sleep(0.5)
    assert not [w for w in workers if Path(f"/proc/{w}").exists() and
                "zombie" not in Path(f"/proc/{w}/status").read_text()]


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_a_signal_to_mopc_alone_stops_its_workers_and_its_contact_check(tmp_path: Path):
    """A signal to mopc alone, not to its process group (a `kill PID`): mopc
    stops the workers and the contact check it forked, and writes nothing."""
    proc = _rendering(tmp_path)
    try:
        helpers = _children(proc.pid)
        assert len(helpers) >= 2
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 128 + signal.SIGTERM
    assert err.splitlines()[-1] == "mopc: stopped by SIGTERM; no output was left half-written"
    assert "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["hand-minute.mop", "hand.body"]
    time.sleep(0.5)
    assert not [h for h in helpers if Path(f"/proc/{h}").exists() and
                "zombie" not in Path(f"/proc/{h}/status").read_text()]


def assert_waiting(pool, ahead: int | None = None) -> None:
    """Both workers have drawn `ahead` frames (a run) ahead and wait, alive,
    for them to be taken."""
    from mop.runtime.parallel import RUN

    ahead = ahead or RUN
    deadline = time.monotonic() + 60
    while pool.queues[0].qsize() < ahead and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(1.0)  # long enough to draw many more frames, were it not waiting
    assert [q.qsize() for q in pool.queues] == [ahead, ahead]
    assert all(p.is_alive() for p in pool.procs)


def test_a_worker_waits_when_it_is_a_run_ahead(film: Path):
    """Memory is bounded: a worker whose frames are not taken stops after
    one run's worth, however long the film; taken in order, all come."""
    from mop.compile import compile_file
    from mop.runtime.parallel import Workers, job_for

    (film / "long.mop").write_text(FILM.replace("RESOLUTION 160, 120", "RESOLUTION 32, 24\nFRAMES 400"))
    compiled = compile_file(film / "long.mop")
    job = job_for(compiled.instructions(), film / "long.mop", overrides={}, shading=None, first=None, last=None,
                  picture="png", ids=False, dump=False, workers=2)
    with Workers(job) as pool:
        assert_waiting(pool)
        numbers = [pool.take(n).number for n in range(1, 401)]
    assert numbers == list(range(1, 401))


def test_a_png_folder_s_worker_may_queue_more_frames_up_to_a_bound(film: Path):
    """A PNG folder's frames are small: a worker may draw up to 64 of them
    ahead of the writer, as long as their pixels come to at most 32 MB; a
    movie's stay at a run (they are lent slots of shared memory)."""
    from mop.compile import compile_file
    from mop.runtime.parallel import PNG_AHEAD, RUN, Workers, job_for, queued

    assert queued("png", 480 * 360) == PNG_AHEAD == 64
    assert queued("png", 640 * 480) == 36  # 32 MB / 921,600 bytes of pixels
    assert queued("png", 640 * 480, ids=True) == 15  # the id buffers, 4 bytes a pixel, too
    assert queued("png", 1920 * 1080) == queued("png", 8000 * 8000) == RUN
    assert queued("yuv", 32 * 24) == queued("rgb", 32 * 24) == queued(None, 32 * 24) == RUN
    # Frames the workers write themselves take no memory in the queue; id buffers still do.
    assert queued("png", 1920 * 1080, written=True) == PNG_AHEAD
    assert queued("png", 640 * 480, ids=True, written=True) == 27  # 32 MB / 1,228,800 bytes of ids

    (film / "long.mop").write_text(FILM.replace("RESOLUTION 160, 120", "RESOLUTION 32, 24\nFRAMES 400"))
    instructions = compile_file(film / "long.mop").film()
    job = job_for(instructions, film / "long.mop", inherit=True, overrides={}, shading=None, first=None, last=None,
                  picture="png", ids=False, dump=False, workers=2, queue=queued("png", 32 * 24))
    assert job.bytecode is None  # a forked worker inherits the program: nothing is encoded before it starts
    with Workers(job) as pool:
        assert_waiting(pool, PNG_AHEAD)
        numbers = [pool.take(n).number for n in range(1, 401)]
    assert numbers == list(range(1, 401))
    sent = job.sendable()  # what a spawned worker is sent
    assert sent.program is None and len(sent.instructions()) == len(instructions)



def frames_in_shared_memory(folder: Path) -> None:
    """A movie's planes come from forked workers through shared memory
    (runtime/handover.py), the same planes one process converts; a worker
    whose frames are not taken stops once every slot is lent, so memory
    stays bounded there too."""
    from mop.compile import compile_file
    from mop.runtime.handover import InSlot
    from mop.runtime.parallel import Workers, job_for, run_share, start_method

    assert start_method() == "fork"
    (folder / "long.mop").write_text(FILM.replace("RESOLUTION 160, 120", "RESOLUTION 33, 25\nFRAMES 200"))
    instructions = compile_file(folder / "long.mop").instructions()
    options = dict(overrides={}, shading=None, first=None, last=None, picture="yuv", ids=False, dump=False)
    alone: list = []
    run_share(job_for(instructions, folder / "long.mop", **options), 0, alone.append)
    assert [item.number for _, item in alone] == list(range(1, 201))
    with Workers(job_for(instructions, folder / "long.mop", **options, workers=2)) as pool:
        assert len(pool.shared) == 2
        assert_waiting(pool)
        for number, (_, one) in enumerate(alone, start=1):
            drawn = pool.take(number)  # its planes are good until the next take
            assert drawn.number == number and not isinstance(drawn.picture, InSlot)
            assert drawn.picture.shape == (39, 34) and np.array_equal(drawn.picture, one.picture)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="workers are forked, and memory files made, on Linux")
def test_a_movie_s_frames_come_in_shared_memory_and_a_worker_waits_for_a_free_slot(film: Path):
    # Workers are forked only from a process with no other thread (start_method),
    # and the test runner's may have some by now (an earlier test's server or
    # event loop): the case runs in a fresh process, as mopc itself is one.
    import multiprocessing

    case = multiprocessing.get_context("spawn").Process(target=frames_in_shared_memory, args=(film,))
    case.start()
    case.join(timeout=120)
    if case.is_alive():
        case.kill()
    assert case.exitcode == 0, "the case failed in its process: its traceback is above, on stderr"


@pytest.mark.parametrize("size", ["200, 150", "100, 76"])
def test_a_movie_whose_picture_changes_size_is_refused_at_that_frame_with_workers(film: Path, size: str):
    # Larger than the first frame, the planes come through the pipe; smaller, in a slot.
    (film / "film.mop").write_text(FILM + f"20, 20 RESOLUTION {size}\n")
    one = run_mopc("run", "film.mop", "-o", "one.mp4", "--jobs", "1", cwd=film)
    two = run_mopc("run", "film.mop", "-o", "two.mp4", "--jobs", "2", cwd=film)
    assert one.returncode == two.returncode == 1
    assert two.stderr == one.stderr
    assert f"frame 20 is {size.replace(', ', 'x')}, but the movie began at 160x120" in one.stderr
    assert not (film / "one.mp4").exists() and not (film / "two.mp4").exists()

# Two boxes, a wall and a cube that a MOVE takes through it on frames 33–44
# (tests/test_contacts.py works the frames out), between two routines that
# never run: a contact warning between two of the compile's others.
BOXES = ("NAME=WALL\nPOINTS\n1 0 -5 -5\n2 2 -5 -5\n3 2 5 -5\n4 0 5 -5\n5 0 -5 5\n6 2 -5 5\n7 2 5 5\n8 0 5 5\n"
         "POLYGONS\n1 4 3 2\n5 6 7 8\n1 2 6 5\n2 3 7 6\n3 4 8 7\n4 1 5 8\nEND WALL\n"
         "NAME=CUBE\nPOINTS\n1 10.1 -.5 -.5\n2 11.1 -.5 -.5\n3 11.1 .5 -.5\n4 10.1 .5 -.5\n"
         "5 10.1 -.5 .5\n6 11.1 -.5 .5\n7 11.1 .5 .5\n8 10.1 .5 .5\n"
         "POLYGONS\n1 4 3 2\n5 6 7 8\n1 2 6 5\n2 3 7 6\n3 4 8 7\n4 1 5 8\nEND CUBE\n")
THROUGH = ('LOAD "boxes.body"\nRESOLUTION 64, 48\nCAMERA 5, 0, 40, 5, 0, 0, 30, 0, 1, 0\n'
           'EARLY: MOVE "CUBE", DX, 0, 0\n1,100 MOVE "CUBE",-25,0,0\nLATE: MOVE "WALL", DY, 0, 0\n')


@pytest.fixture
def boxes(tmp_path: Path) -> Path:
    (tmp_path / "boxes.body").write_text(BOXES)
    (tmp_path / "through.mop").write_text(THROUGH)
    return tmp_path


def test_a_run_with_workers_says_the_warnings_one_process_says(boxes: Path):
    """Its contact check runs beside the workers (mop/aside.py), and its
    warnings come among the compile's others, in the order of their lines."""
    one = run_mopc("run", "through.mop", "-o", "one/", "--jobs", "1", cwd=boxes)
    two = run_mopc("run", "through.mop", "-o", "two/", "--jobs", "2", cwd=boxes)
    assert one.returncode == two.returncode == 0, one.stderr + two.stderr
    said = one.stderr.splitlines()
    assert [line.split(": warning: ")[0] for line in said if ": warning: " in line] == [
        "through.mop:4:21", "through.mop:5:1", "through.mop:6:20"]
    assert "CUBE passes into WALL" in said[3] and said[-1] == "wrote one/ (100 frames)"
    assert two.stderr == one.stderr.replace("one/", "two/")
    assert files(boxes / "two") == files(boxes / "one")


def test_a_run_with_workers_that_fails_still_says_every_warning(boxes: Path):
    (boxes / "taken").mkdir()
    (boxes / "taken" / "notes.txt").write_text("not mopc's")
    one = run_mopc("run", "through.mop", "-o", "taken/", "--jobs", "1", cwd=boxes)
    two = run_mopc("run", "through.mop", "-o", "taken/", "--jobs", "2", cwd=boxes)
    assert one.returncode == two.returncode == 1
    assert "CUBE passes into WALL" in two.stderr and "error:" in two.stderr.splitlines()[-1]
    assert two.stderr == one.stderr


def test_a_program_with_errors_says_its_contacts_too_with_workers(boxes: Path):
    (boxes / "through.mop").write_text(THROUGH + 'ROTATE "CUBE", 1, 90\n')  # CUBE has no axis
    one = run_mopc("run", "through.mop", "-o", "out/", "--jobs", "1", cwd=boxes)
    two = run_mopc("run", "through.mop", "-o", "out/", "--jobs", "2", cwd=boxes)
    assert one.returncode == two.returncode == 1
    assert "CUBE passes into WALL" in one.stderr and "error:" in one.stderr
    assert two.stderr == one.stderr


@pytest.mark.parametrize("option", ["--werror", "--contacts=error"])
def test_contacts_that_stop_the_program_stop_it_before_any_frame_with_workers(boxes: Path, option: str):
    r = run_mopc("run", "through.mop", "-o", "out/", "--jobs", "2", option, cwd=boxes)
    assert r.returncode == 1 and "CUBE passes into WALL" in r.stderr
    assert sorted(p.name for p in boxes.iterdir()) == ["boxes.body", "through.mop"]
