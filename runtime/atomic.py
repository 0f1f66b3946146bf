"""Outputs are written whole or not at all, and never over the user's work.

A file is written into a temporary name beside its target and renamed over it
only when everything has been written. A folder of frames is filled beside its
target and swapped into its place at the end, so that it holds exactly the
frames of the last run; a folder that mopc did not make is never replaced
(docs/cli.md). `refuse_overwrites` checks, before anything is written, that no
output of a command is one of its inputs, or another of its outputs."""

from __future__ import annotations

import errno
import os
import shutil
import stat
import sys
import tempfile
from contextlib import contextmanager
from pathlib import Path
from collections.abc import Iterable, Iterator
from typing import IO

from .errors import MopError

# The file that marks a folder as made by mopc, listing the files it wrote.
MARKER = ".mopc-frames"
MARKER_HEADER = ("# mopc wrote this folder. The next run that writes here replaces it whole,\n"
                 "# so it refuses to when the folder holds a file not listed below.\n")


# ------------------------------------------------------------------ stopping signals


class Stopped(BaseException):
    """A signal asked mopc to stop. Raised where the program is, so that every
    output being written is removed on the way out, as for Ctrl-C; a
    BaseException, so that no `except Exception` stops it on the way."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


# Every signal that ends a process by default and can be caught: a render
# stopped by any of them leaves no hidden .NAME.*.part file behind.
STOP_SIGNALS = ("SIGTERM", "SIGHUP", "SIGQUIT", "SIGXCPU", "SIGXFSZ", "SIGUSR1", "SIGUSR2", "SIGALRM",
                "SIGVTALRM", "SIGPROF")
_stop_asked: int | None = None  # the signal that asked, once one has


@contextmanager
def stop_on_signals() -> Iterator[None]:
    """Within: the stopping signals raise `Stopped`, and their handlers are
    put back after (the caller may be another program, a test). Signals that
    were ignored stay ignored (`nohup`)."""
    import signal
    import threading

    global _stop_asked

    def stop(signum, frame):
        global _stop_asked
        _stop_asked = signum
        raise Stopped(signum)

    def unraisable(info, earlier=sys.unraisablehook):
        # A signal that lands in a callback Python cannot raise from (a
        # weakref's, as the import system's module locks use) has its Stopped
        # printed as "Exception ignored" with a traceback: say nothing then,
        # since the stop is recorded and raise_if_stopped raises it again.
        if not isinstance(info.exc_value, Stopped):
            earlier(info)

    before = {}
    if threading.current_thread() is threading.main_thread():  # only it may set handlers, and it gets signals
        for name in STOP_SIGNALS:
            sig = getattr(signal, name, None)
            if sig is not None and signal.getsignal(sig) in (signal.SIG_DFL, None):
                before[sig] = signal.signal(sig, stop)
    hook, sys.unraisablehook = sys.unraisablehook, unraisable
    try:
        yield
    finally:
        sys.unraisablehook = hook
        for sig, handler in before.items():
            signal.signal(sig, handler)
        _stop_asked = None


def raise_if_stopped() -> None:
    """`Stopped` again, if a signal asked to stop: a library may swallow the
    exception a handler raises inside its callbacks (PyAV does, in the file
    writes of a movie), and then nothing may be committed all the same."""
    if _stop_asked is not None:
        raise Stopped(_stop_asked)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _folder_of(path: Path) -> Path:
    return path.parent if str(path.parent) else Path(".")


@contextmanager
def atomic_output(path: str | os.PathLike, mode: str = "wb", *, replace: bool = True,
                  permissions: int | None = None) -> Iterator[IO]:
    """Open a temporary file for writing; on success it becomes `path`, on any
    exception it is removed and `path` is left as it was. With `replace=False`
    an existing `path` is never replaced: FileExistsError instead. The file
    gets `permissions`, or an ordinary new file's."""
    path = Path(path)
    # Found now, not by the rename after all the work is done; os.path's test,
    # as Path.is_dir raises for a name too long to look up.
    if os.path.isdir(path):
        raise MopError(f"cannot write '{path}': it is a folder")
    if _special(path):
        with _write_through(path, mode) as f:
            yield f
        return
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=_folder_of(path))
    except OSError as err:
        raise MopError(f"cannot write '{path}': {err.strerror or err}") from None
    try:
        with os.fdopen(fd, mode, encoding=None if "b" in mode else "utf-8") as f:
            yield f
        # mkstemp makes the file private; the output is an ordinary file.
        os.chmod(tmp, 0o666 & ~_umask() if permissions is None else permissions)
        raise_if_stopped()
        if replace:
            os.replace(tmp, path)
        else:
            _link_new(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def _special(path: Path) -> bool:
    """An output that is not a file to replace: a device, a FIFO or a socket
    (`--dump-state /dev/stdout`), or any name under /dev or /proc. Renaming
    a temporary file over one would replace the name itself (as root, the
    link /dev/stdout), not write to what it stands for."""
    if os.path.realpath(path).startswith(("/dev/", "/proc/")) or os.path.abspath(path).startswith(("/dev/", "/proc/")):
        return True
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return False
    return not (stat.S_ISREG(mode) or stat.S_ISDIR(mode))


@contextmanager
def _write_through(path: Path, mode: str) -> Iterator[IO]:
    """Write straight into a device or a FIFO, as it is made: such an output
    cannot be taken back, so it is the one kind that is not written whole.
    A FIFO that no program reads is refused, not waited on."""
    try:
        fd = os.open(path, os.O_WRONLY | os.O_NONBLOCK | os.O_APPEND | getattr(os, "O_CLOEXEC", 0))
    except OSError as err:
        reason = "no program is reading it" if err.errno == errno.ENXIO else (err.strerror or str(err))
        raise MopError(f"cannot write '{path}': {reason}") from None
    os.set_blocking(fd, True)  # opened without waiting; written as any output is
    with os.fdopen(fd, mode.replace("x", "w"), encoding=None if "b" in mode else "utf-8") as f:
        yield f


def rewrite(path: str | os.PathLike, text: str) -> Path:
    """Replace the text of the file at `path` whole, as a careful formatter
    does: through a symbolic link the file it points to is rewritten and the
    link stays; the file keeps its permissions (and, where allowed, its
    owner). A read-only file, or one with several names (hard links, which
    a replacement would part and a write in place could leave half-written),
    is refused with nothing written. Returns the file written."""
    shown = os.fspath(path)
    target = Path(os.path.realpath(path))
    try:
        info = os.stat(target)
    except OSError as err:
        raise MopError(f"cannot write '{shown}': {err.strerror or err}") from None
    if not info.st_mode & 0o200 or not os.access(target, os.W_OK):
        raise MopError(f"'{shown}' is read-only: mopc leaves it as it is (make it writable first)")
    if info.st_nlink > 1:
        raise MopError(f"'{shown}' has {info.st_nlink} names (hard links): rewriting it would part them, so "
                       f"mopc leaves it as it is; write the formatted text elsewhere (mopc fmt {shown} > NEW.mop)")
    with atomic_output(target, "w", permissions=info.st_mode & 0o7777) as f:
        f.write(text)
        f.flush()
        try:
            os.chown(f.fileno(), info.st_uid, info.st_gid)
        except OSError:
            pass  # only root may give a file away; the owner is then the writer, as with any new file
    return target


def _link_new(tmp: str, path: Path) -> None:
    """Give `tmp` the name `path` only if no file has it: a hard link fails
    rather than replace, even against another process taking the same name."""
    try:
        os.link(tmp, path)
    except FileExistsError:
        raise
    except OSError:
        # A file system without hard links: the check and the rename are two steps.
        if os.path.lexists(path):
            raise FileExistsError(path) from None
        os.replace(tmp, path)
        return
    os.unlink(tmp)


# ------------------------------------------------------------------ frame folders


def _listed(folder: Path) -> set[str] | None:
    """The files mopc wrote into `folder`, from its marker; None without one."""
    from .source import read_source

    try:
        # Through the checked opener: a FIFO put in the marker's place must not hang the run.
        text = read_source(folder / MARKER, "marker")
    except MopError:
        return None
    return {line for line in text.splitlines() if line and not line.startswith("#")}


def _shown(path: str | os.PathLike) -> str:
    text = os.fspath(path)
    return text if text.endswith(("/", os.sep)) else text + "/"


def check_replaceable(path: str | os.PathLike) -> None:
    """Refuse a folder that replacing would lose work in: a file where the
    folder should be, a non-empty folder mopc did not make, or one that holds
    files it did not write."""
    path = Path(path)
    if not os.path.lexists(path):
        return
    if not path.is_dir():
        raise MopError(f"cannot write frames into '{path}': it is a file, not a folder")
    try:
        entries = set(os.listdir(path))
    except OSError as err:
        raise MopError(f"cannot write frames into '{_shown(path)}': {err.strerror or err}") from None
    if not entries:
        return
    listed = _listed(path)
    if listed is None:
        raise MopError(f"'{_shown(path)}' is not empty and mopc did not make it (it holds {_some(entries)}): "
                       "a folder of frames is replaced whole, so write into a new or empty folder, or one mopc made")
    foreign = entries - listed - {MARKER}
    if foreign:
        raise MopError(f"'{_shown(path)}' holds {_some(foreign)}, which mopc did not write there: a folder of "
                       "frames is replaced whole, so move it out first or write into another folder")


def _some(names: set[str]) -> str:
    first, *rest = sorted(names)
    return f"'{first}'" + (f" and {len(rest)} more" if rest else "")


@contextmanager
def atomic_directory(path: str | os.PathLike) -> Iterator[Path]:
    """A temporary folder beside `path` to fill; on success it takes the place
    of `path` (which then holds exactly the new files and the marker), on any
    exception it is removed and `path` is left as it was. A `path` that
    `check_replaceable` refuses is refused before anything is written."""
    shown = path
    check_replaceable(path)
    # Through a symbolic link to the folder the link stays, and its target is replaced.
    path = Path(os.path.realpath(path))
    try:
        tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".part", dir=_folder_of(path)))
    except OSError as err:
        raise MopError(f"cannot write '{_shown(shown)}': {err.strerror or err}") from None
    try:
        yield tmp
        written = sorted(p.name for p in tmp.iterdir())
        (tmp / MARKER).write_text(MARKER_HEADER + "".join(f"{name}\n" for name in written), encoding="utf-8")
        os.chmod(tmp, 0o777 & ~_umask())
        # A file may have been put into the folder while the frames were drawn.
        check_replaceable(shown)
        raise_if_stopped()
        _swap_in(tmp, path)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def _swap_in(new: Path, path: Path) -> None:
    """Put folder `new` in the place of `path`; `new` is gone afterwards."""
    if not os.path.lexists(path):
        os.rename(new, path)
        return
    if _exchange(new, path):
        shutil.rmtree(new)  # it holds the old frames now
        return
    # No atomic exchange here: move the old folder aside, the new one in, and
    # the old one back should the second rename fail.
    aside = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".old", dir=path.parent))
    os.rename(path, aside / path.name)
    try:
        os.rename(new, path)
    except BaseException:
        os.rename(aside / path.name, path)
        raise
    finally:
        shutil.rmtree(aside, ignore_errors=True)


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths in one step where the system can (Linux renameat2,
    macOS renamex_np); False where it cannot, having changed nothing."""
    import ctypes
    import ctypes.util

    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or None, use_errno=True)
        if sys.platform.startswith("linux") and hasattr(libc, "renameat2"):
            at_fdcwd, rename_exchange = -100, 2
            status = libc.renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange)
        elif sys.platform == "darwin" and hasattr(libc, "renamex_np"):
            rename_swap = 2
            status = libc.renamex_np(os.fsencode(a), os.fsencode(b), rename_swap)
        else:
            return False
    except OSError:
        return False
    return status == 0


# ------------------------------------------------------------------ inputs and outputs


def _same(a: Path, b: Path) -> bool:
    """The same file: by identity where both exist (a hard link or a symbolic
    link to a file is that file), else by resolved path."""
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.realpath(a) == os.path.realpath(b)


def _inside(path: Path, folder: Path) -> bool:
    real, top = Path(os.path.realpath(path)), Path(os.path.realpath(folder))
    return real != top and top in real.parents


def refuse_overwrites(inputs: Iterable[tuple[str, str | os.PathLike]],
                      outputs: Iterable[tuple[str, str | os.PathLike | None, bool]]) -> None:
    """Raise before anything is written if an output would replace an input or
    another output. `inputs` are (what it is, path): ("the program", "film.mop");
    `outputs` are (option, path or None, whether it is a folder replaced whole)."""
    read = [(what, Path(p)) for what, p in inputs]
    written = [(option, p, folder) for option, p, folder in outputs if p is not None and os.fspath(p) != "-"]
    for option, out, folder in written:
        target = Path(out)
        shown = _shown(out) if folder else os.fspath(out)
        for what, path in read:
            if _same(target, path):
                if os.path.abspath(target) == os.path.abspath(path):
                    said = f"{option} '{shown}' is {what}"
                else:
                    said = f"{option} '{shown}' is the same file as {what}, '{path}'"
                raise MopError(f"{said}: mopc never writes over an input; name another output")
            if folder and _inside(path, target):
                raise MopError(f"{option} '{shown}' holds {what}, '{path}': a folder of frames is replaced "
                               "whole; write the frames into another folder")
    for i, (option, out, folder) in enumerate(written):
        for other, out2, folder2 in written[i + 1:]:
            if _same(Path(out), Path(out2)):
                raise MopError(f"{option} and {other} both name '{os.fspath(out)}': give each output its own name")
            for (o1, p1, f1), (o2, p2, f2) in (((option, out, folder), (other, out2, folder2)),
                                               ((other, out2, folder2), (option, out, folder))):
                if f1 and _inside(Path(p2), Path(p1)):
                    inner = _shown(p2) if f2 else os.fspath(p2)
                    raise MopError(f"{o2} '{inner}' is inside {o1} '{_shown(p1)}', a folder of frames that is "
                                   "replaced whole: put it elsewhere")
