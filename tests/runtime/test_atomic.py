"""Writing whole or not at all, and never over the user's work: the pieces
`mopc` builds on, tried where the command line cannot reach (a system without
an atomic exchange of folders, a failure half-way through, a name taken by
another process)."""

from __future__ import annotations

import pytest

from mop.runtime import atomic
from mop.runtime.atomic import MARKER, atomic_directory, atomic_output, refuse_overwrites
from mop.runtime.errors import MopError


def fill(folder, names):
    for name in names:
        (folder / name).write_text(name)


def contents(folder) -> dict:
    return {p.name: p.read_text() for p in sorted(folder.iterdir()) if p.name != MARKER}


@pytest.mark.parametrize("exchange", [True, False], ids=["atomic exchange", "two renames"])
def test_a_folder_is_replaced_whole(tmp_path, monkeypatch, exchange):
    if not exchange:
        monkeypatch.setattr(atomic, "_exchange", lambda a, b: False)
    out = tmp_path / "out"
    with atomic_directory(out) as tmp:
        fill(tmp, ["frame_0001.png", "frame_0002.png", "frame_0003.png"])
    with atomic_directory(out) as tmp:
        fill(tmp, ["frame_0002.png"])
    assert contents(out) == {"frame_0002.png": "frame_0002.png"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # nothing left beside it


def test_a_failure_half_way_leaves_the_old_folder(tmp_path):
    out = tmp_path / "out"
    with atomic_directory(out) as tmp:
        fill(tmp, ["frame_0001.png"])
    with pytest.raises(RuntimeError):
        with atomic_directory(out) as tmp:
            fill(tmp, ["frame_0009.png"])
            raise RuntimeError("the renderer failed")
    assert contents(out) == {"frame_0001.png": "frame_0001.png"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_a_file_put_in_while_the_frames_are_drawn_is_kept(tmp_path):
    out = tmp_path / "out"
    with atomic_directory(out) as tmp:
        fill(tmp, ["frame_0001.png"])
    with pytest.raises(MopError, match="holds 'late.txt', which mopc did not write there"):
        with atomic_directory(out) as tmp:
            fill(tmp, ["frame_0001.png"])
            (out / "late.txt").write_text("written meanwhile")
    assert contents(out) == {"frame_0001.png": "frame_0001.png", "late.txt": "written meanwhile"}


def test_a_folder_through_a_symbolic_link(tmp_path):
    (tmp_path / "real").mkdir()
    (tmp_path / "link").symlink_to("real")
    with atomic_directory(tmp_path / "link") as tmp:
        fill(tmp, ["frame_0001.png"])
    assert (tmp_path / "link").is_symlink()  # the link stays; its target is the new folder
    assert contents(tmp_path / "real") == {"frame_0001.png": "frame_0001.png"}


def test_a_file_where_the_folder_should_be(tmp_path):
    (tmp_path / "out").write_text("a file")
    with pytest.raises(MopError, match="it is a file, not a folder"):
        with atomic_directory(tmp_path / "out"):
            pass


def test_a_new_name_is_never_taken_from_another(tmp_path):
    (tmp_path / "display_0001.png").write_bytes(b"earlier")
    with pytest.raises(FileExistsError):
        with atomic_output(tmp_path / "display_0001.png", replace=False) as f:
            f.write(b"later")
    assert (tmp_path / "display_0001.png").read_bytes() == b"earlier"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["display_0001.png"]


def test_outputs_against_inputs_compare_files_not_names(tmp_path):
    (tmp_path / "film.mop").write_text("DISPLAY\n")
    (tmp_path / "alias.mob").hardlink_to(tmp_path / "film.mop")
    with pytest.raises(MopError, match="is the same file as the program"):
        refuse_overwrites([("the program", tmp_path / "film.mop")], [("-o", tmp_path / "alias.mob", False)])
    with pytest.raises(MopError, match="both name"):
        refuse_overwrites([], [("-o", tmp_path / "a.gif", False), ("--dump-state", tmp_path / "x/../a.gif", False)])
    refuse_overwrites([("the program", tmp_path / "film.mop")],
                      [("-o", tmp_path / "film.mob", False), ("-o", "-", False), ("--ids", None, True)])


def test_a_stop_that_python_cannot_raise_is_not_printed_and_other_errors_still_are(monkeypatch):
    """A signal that lands in a weakref callback (the import system's module
    locks use them) would have its Stopped printed as "Exception ignored" with
    a traceback, in the middle of mopc's one-line message."""
    import sys
    import weakref

    from mop.runtime.atomic import Stopped, stop_on_signals

    reported = []
    monkeypatch.setattr(sys, "unraisablehook", lambda info: reported.append(info.exc_type))

    class Thing:
        pass

    def raise_stop(ref):
        raise Stopped(15)

    def raise_other(ref):
        raise ValueError("a real fault")

    with stop_on_signals():
        a, b = Thing(), Thing()
        refs = [weakref.ref(a, raise_stop), weakref.ref(b, raise_other)]
        del a, b
    assert reported == [ValueError] and len(refs) == 2
