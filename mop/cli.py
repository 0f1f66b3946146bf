"""The `mopc` command line: one subcommand a job, user errors reported as
`file:line:col: error: message` with the line and a caret, exit status 1."""

from __future__ import annotations

import argparse
import os
import re
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from . import __version__
from .runtime.errors import MopError
from .runtime.opcodes import MAX_LEVELS, SHADING_MODES

if TYPE_CHECKING:
    from .runtime.parallel import Gather


def _frames(text: str) -> tuple[int | None, int | None]:
    m = re.fullmatch(r"\s*(\d*)\s*:\s*(\d*)\s*", text)
    if not m or (m[1] and int(m[1]) < 1) or (m[1] and m[2] and int(m[2]) < int(m[1])):
        raise argparse.ArgumentTypeError("expected A:B with 1 <= A <= B (either may be left out)")
    return (int(m[1]) if m[1] else None, int(m[2]) if m[2] else None)


def _fps(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not 0.1 <= value <= 1000:
        raise argparse.ArgumentTypeError("expected a number of frames a second, from 0.1 to 1000")
    return value


def _size(text: str) -> tuple[int, int]:
    from .runtime.opcodes import MAX_PIXELS

    m = re.fullmatch(r"(\d+)[xX](\d+)", text.strip())
    if not m or not (1 <= int(m[1]) <= MAX_PIXELS and 1 <= int(m[2]) <= MAX_PIXELS):
        raise argparse.ArgumentTypeError(f"expected WxH, each from 1 to {MAX_PIXELS}")
    return int(m[1]), int(m[2])


def _depth(text: str) -> int:
    if not re.fullmatch(r"\s*\d{1,6}\s*", text) or int(text) < 1:
        raise argparse.ArgumentTypeError("expected a whole number of levels, 1 or more")
    return int(text)


def _jobs(text: str) -> int | str:
    if text.strip().lower() == "auto":
        return "auto"
    if not text.strip().isdigit() or not 1 <= int(text) <= 1024:
        raise argparse.ArgumentTypeError("expected a number of worker processes from 1 to 1024, or auto")
    return int(text)


def _port(text: str) -> int:
    if not text.isdigit() or not 0 <= int(text) <= 65535:
        raise argparse.ArgumentTypeError("expected a port from 0 to 65535 (0: a free one)")
    return int(text)


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="mopc", description="MOP and MOTION: computer generated movies after Catmull (1972).")
    p.add_argument("--version", action="version", version=f"mopc {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    new = sub.add_parser("new", help="make a folder to start in: the paper's flaps, the hand and programs that move it")
    new.add_argument("folder", type=Path, metavar="DIR", help="the folder (made if need be; nothing in it is replaced)")
    new.set_defaults(handler=cmd_new)

    comp = sub.add_parser("compile", help="compile a MOP program into MOTION bytecode or text")
    comp.add_argument("input", type=Path)
    comp.add_argument("-o", "--output", type=Path,
                      help="where to write (default: the input's name with .mob or .motion; '-' for stdout)")
    comp.add_argument("--emit", choices=("bytecode", "motion"), default="bytecode")
    comp.add_argument("-g", "--source-map", action="store_true",
                      help="record which MOP statements made each instruction")
    _werror(comp)
    _conflict_options(comp)
    comp.set_defaults(handler=cmd_compile)

    chk = sub.add_parser("check", help="report every problem in a MOP program; exit 1 if there are any")
    chk.add_argument("input", type=Path)
    _werror(chk)
    _conflict_options(chk)
    chk.set_defaults(handler=cmd_check)

    run = sub.add_parser("run", help="run a program (.mop, .motion or .mob)")
    run.add_argument("input", type=Path)
    # A string, not a Path: a trailing / says "a folder" and a Path would drop it.
    run.add_argument("-o", "--output", help="pictures or a movie (OUT.mp4, OUT.gif, DIR/, still.png)")
    run.add_argument("--frames", type=_frames, default=(None, None), metavar="A:B", help="only frames A to B")
    run.add_argument("--size", type=_size, metavar="WxH", help="picture size, overriding RESOLUTION")
    run.add_argument("--dump-state", type=Path, metavar="FILE.jsonl", help="write every frame's state as JSON lines")
    run.add_argument("--fps", type=_fps, default=24.0, help="frames a second of a movie (default 24)")
    run.add_argument("--shading", choices=[m.lower() for m in SHADING_MODES], type=str.lower,
                     help="overrides the program's SHADING")
    _subdivide(run)
    run.add_argument("--aa", action="store_true",
                     help="anti-aliased edges, as ANTIALIAS ON in the program (docs/renderer.md)")
    run.add_argument("--ids", type=Path, metavar="DIR/", help="write each frame's polygon-id buffer (frame_NNNN.npy)")
    run.add_argument("--timings", action="store_true",
                     help="say where the time went: compile, posing, rendering, encoding")
    run.add_argument("--jobs", type=_jobs, default="auto", metavar="N",
                     help="draw frames in N worker processes (1: in mopc itself); 'auto', the default: one a "
                          "core this process may use, for a film long enough to gain from it (docs/cli.md)")
    run.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                     help="draw the frames on the Dask cluster of this scheduler (default: $MOPC_SCHEDULER; "
                          "needs pip install 'mop-lang[cluster]'; docs/cluster.md)")
    run.add_argument("--shared-folder", action="store_true",
                     help="with --scheduler and -o DIR/: the workers write the frames into DIR themselves "
                          "(DIR must be at the same path on every worker)")
    run.add_argument("--resume", action="store_true",
                     help="write -o DIR/'s frames as they are drawn, and draw only those an earlier --resume "
                          "of the same program, bodies and options left missing or damaged")
    _werror(run)
    _conflict_options(run)
    run.set_defaults(handler=cmd_run)

    contact = sub.add_parser("contact", help="a contact sheet: N frames evenly spaced, in a labelled grid")
    contact.add_argument("input", type=Path)
    contact.add_argument("--frames", type=int, required=True, metavar="N", help="how many frames")
    contact.add_argument("-o", "--output", type=Path, required=True, help="SHEET.png")
    contact.add_argument("--columns", type=int, help="frames in a row (default: up to 4)")
    contact.add_argument("--size", type=_size, metavar="WxH", help="size of each frame (default: the program's RESOLUTION)")
    contact.add_argument("--shading", choices=[m.lower() for m in SHADING_MODES], type=str.lower)
    _subdivide(contact)
    contact.add_argument("--aa", action="store_true", help="anti-aliased edges, as ANTIALIAS ON in the program")
    _werror(contact)
    _conflict_options(contact)
    contact.set_defaults(handler=cmd_contact)

    timeline = sub.add_parser("timeline", help="the action map: a bar per statement instance along the frames")
    timeline.add_argument("input", type=Path)
    timeline.add_argument("-o", "--output", type=Path, required=True, help="MAP.svg or MAP.png")
    timeline.add_argument("--depth", type=_depth, default=None, metavar="N",
                          help="open calls and groups to N levels (1, the default: a row per statement "
                               "or call of the program)")
    _werror(timeline)
    _conflict_options(timeline)
    timeline.set_defaults(handler=cmd_timeline)

    studio = sub.add_parser("studio", help="the film beside its program, in a browser: play, scrub, retime its bars",
                            description="Serve the studio for a MOP program on 127.0.0.1 (docs/studio.md).")
    studio.add_argument("input", type=Path)
    studio.add_argument("--port", type=_port, default=0, help="the port to listen on (default: a free one)")
    studio.add_argument("--fps", type=_fps, default=24.0, help="frames a second when playing (default 24)")
    studio.add_argument("--no-browser", action="store_true", help="print the address only; open no browser")
    studio.set_defaults(handler=cmd_studio)

    repl = sub.add_parser("repl", help="the teletype: MOTION instructions one line at a time")
    repl.add_argument("bodies", type=Path, nargs="*", metavar="BODY.body", help="bodies to load first")
    repl.add_argument("--log", type=Path, metavar="FILE.motion",
                      help="journal every accepted instruction; an existing journal is replayed and appended to")
    repl.add_argument("--overwrite", action="store_true",
                      help="name pictures by frame number, replacing display_NNNN.png of earlier sessions "
                           "(by default they are numbered on after the highest)")
    repl.set_defaults(handler=cmd_repl)

    asm = sub.add_parser("asm", help="assemble MOTION text into bytecode")
    asm.add_argument("input", type=Path)
    asm.add_argument("-o", "--output", type=Path, help="OUT.mob (default: the input's name with .mob)")
    asm.set_defaults(handler=cmd_asm)

    dis = sub.add_parser("dis", help="disassemble bytecode into MOTION text")
    dis.add_argument("input", type=Path)
    dis.set_defaults(handler=cmd_dis)

    fmt = sub.add_parser("fmt", help="print a MOP program in canonical layout")
    fmt.add_argument("input", type=Path)
    how = fmt.add_mutually_exclusive_group()
    how.add_argument("--check", action="store_true", help="print nothing; exit 1 if the program is not formatted")
    how.add_argument("-i", "--in-place", action="store_true", help="rewrite the file in place")
    fmt.add_argument("--style", choices=("classic", "natural"),
                     help="write every statement classic (commas, quoted names) or in words; "
                          "by default each keeps its own")
    fmt.set_defaults(handler=cmd_fmt)

    # The transports are the flags LSP clients append to the server's command
    # line (vscode-languageclient adds --stdio): rejecting them once kept the
    # server from ever starting in VS Code.
    lsp = sub.add_parser("lsp", help="the language server, on standard input and output",
                         description="The MOP language server. LSP on standard input and output unless told "
                                     "otherwise; with --socket or --pipe it connects to the editor, which listens.")
    transport = lsp.add_mutually_exclusive_group()
    transport.add_argument("--stdio", action="store_true", help="standard input and output (the default)")
    transport.add_argument("--socket", type=int, metavar="PORT", help="connect to the editor on 127.0.0.1:PORT")
    transport.add_argument("--pipe", metavar="NAME", help="connect to the editor's named pipe (a Unix socket path)")
    transport.add_argument("--node-ipc", action="store_true",
                           help="not supported: Node's IPC channel joins two Node.js processes")
    lsp.add_argument("--clientProcessId", type=int, metavar="PID",
                     help="the editor's process; accepted and not needed (the server ends when the connection closes)")
    lsp.set_defaults(handler=cmd_lsp)
    return p


def _subdivide(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--subdivide", type=_levels, metavar="N",
                        help="draw the surfaces subdivided N times by Catmull–Clark rules, overriding the "
                             f"program's SUBDIVIDE (0 to {MAX_LEVELS}; docs/renderer.md)")


def _levels(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = -1
    if not 0 <= value <= MAX_LEVELS:
        raise argparse.ArgumentTypeError(f"expected a whole number of levels from 0 to {MAX_LEVELS}")
    return value


def _werror(command: argparse.ArgumentParser) -> None:
    command.add_argument("--werror", action="store_true",
                         help="treat warnings as errors: report them and exit 1 (a .mop program only)")


def _conflict_options(command: argparse.ArgumentParser) -> None:
    from .conflicts import MODES

    command.add_argument("--limits", choices=MODES, default="error",
                         help="an axis turned outside its RANGE: an error (the default), a warning, or not checked")
    command.add_argument("--contacts", choices=MODES, default="warning",
                         help="an object passing into another: a warning (the default), an error, or not checked "
                              "(a .mop program only)")


def _policy(args):
    from .conflicts import Policy

    return Policy(limits=args.limits, contacts=args.contacts)


def _compile(path: Path, werror: bool, relative_to: Path | None = None, policy=None, say: bool = True):
    """Compile a .mop program, its warnings shown on standard error (unless
    not `say`); an error, or a warning under --werror, raises MopErrors with
    all of them."""
    from .compile import compile_file
    from .conflicts import Policy

    compiled = compile_file(path, relative_to=relative_to, werror=werror, policy=policy or Policy())
    if say:
        _say_warnings(compiled.warnings)
    return compiled


def _say_warnings(warnings) -> None:
    """A program's warnings, in the order of their places."""
    from .runtime.errors import MopErrors, in_order

    if warnings:
        _say(MopErrors(in_order(warnings)).format())


def _instructions(path: Path, werror: bool = False, policy=None):
    """The MOTION program of a program of any kind: a .mop is compiled (with
    its source map, so that errors at run time point into the .mop). Either
    way it is kept compact and makes its instructions as they are run
    (docs/limits.md, Films)."""
    from .runtime.vm import load_instructions

    if path.suffix == ".mop":
        return _compile(path, werror, policy=policy).film()
    return load_instructions(path)


def _vm_limits(args) -> str:
    """The VM checks the ranges of MOTION it is given; a .mop program's
    were checked by the compiler, which said what it found."""
    return "off" if args.input.suffix == ".mop" else args.limits


def _frames_shown(instructions, first: int | None, last: int | None) -> int:
    displays = instructions.count("DISPLAY")
    lo, hi = first or 1, min(last or displays, displays)
    return max(0, hi - lo + 1)


def _count(n: int, what: str) -> str:
    return f"{n:,} {what}{'' if n == 1 else 's'}"


def _wrote(path, what: str, folder: bool = False) -> None:
    """Say where a command wrote: on standard error, which keeps standard
    output for what programs read (answers, `dis`, `-o -`)."""
    shown = os.fspath(path)
    if folder and not shown.endswith(("/", os.sep)):
        shown += "/"
    _say(f"wrote {shown} ({what})")


def _say(line: str) -> None:
    sys.stdout.flush()  # after the answers already printed, when both streams go to one place
    print(line, file=sys.stderr)


def _program_inputs(path: Path, instructions) -> list[tuple[str, Path]]:
    """What running a program reads: the program, the bodies it LOADs and the
    MOTION files it READs (and theirs), as far as they can be read now; the
    run reports those that cannot."""
    from .runtime.source import folder_of
    from .runtime.vm import MAX_READ_DEPTH, load_instructions

    found = [("the program", path)]
    seen = {os.path.realpath(path)}

    def visit(instructions, base: Path, depth: int) -> None:
        for ins in instructions.where("LOAD", "READ"):
            if ins.op.mnemonic == "LOAD":
                found.append(("a body the program loads", base / ins.args[0]))
            elif ins.op.mnemonic == "READ":
                named = base / ins.args[0]
                found.append(("a file the program READs", named))
                # No deeper than a run goes: the run says why it stops there.
                if os.path.realpath(named) not in seen and depth <= MAX_READ_DEPTH:
                    seen.add(os.path.realpath(named))
                    try:
                        visit(load_instructions(named), folder_of(named), depth + 1)
                    except MopError:
                        pass

    visit(instructions, folder_of(path), 1)
    return found


def _body_inputs(compiled) -> list[tuple[str, Path]]:
    """The body files a compiled MOP program loaded."""
    files = dict.fromkeys(o.file for o in compiled.definitions.scene.objects)
    return [("a body the program loads", Path(f)) for f in files]


def _nothing_to_draw(program, option: str, target, frames: int, first: int | None, last: int | None) -> MopError:
    if frames == 0:  # the program's fault, so it is named; a --frames past the end is the command line's
        return MopError(f"the film has no frames (no DISPLAY): nothing to write to {option} '{target}'",
                        place=str(program))
    return MopError(f"--frames {first or ''}:{last or ''} is past the film's last frame ({frames:,}): "
                    f"nothing to write to {option} '{target}'")


def cmd_run(args) -> int:
    from contextlib import ExitStack, nullcontext
    from dataclasses import replace
    from time import perf_counter

    from .aside import BEHIND_ENCODER, BESIDE_WORKERS, ContactsAside, goes_aside

    from .runtime.atomic import refuse_overwrites
    from .runtime.sinks import (Fanout, FrameRange, IdFrames, PngFrames, Pictures, SinglePng, StateDump,
                                names_a_folder, picture_writer)
    from .runtime.vm import VM, FrameSink

    started = perf_counter()
    first, last = args.frames
    overrides = _picture_overrides(args)
    if args.size and args.output is not None and str(args.output).lower().endswith(".mp4"):
        from .runtime.sinks import mp4_problem

        problem = mp4_problem(*args.size)
        if problem:  # said before the program is even compiled
            raise MopError(problem)
    # With workers to draw the film, its contact check runs beside them (mop/aside.py).
    aside = goes_aside(args, _has_workers(args))
    if aside:
        try:
            program = _compile(args.input, args.werror, policy=replace(_policy(args), contacts="off"), say=False)
        except MopError:  # said with its contacts, as one process says it
            program = _compile(args.input, args.werror, policy=_policy(args))
        instructions = program.film()
    else:
        instructions = _instructions(args.input, args.werror, _policy(args))
    compiled = perf_counter()
    said = not aside  # whether the compile's warnings have been said
    # Forked first, as the workers are, before any thread of mopc's own.
    # A movie's film waits for its encoder, a folder's for its workers (mop/aside.py).
    nice = BEHIND_ENCODER if args.output is not None and not names_a_folder(args.output) else BESIDE_WORKERS
    with ContactsAside(program, nice) if aside else nullcontext() as contacts:
        try:
            to_folder = args.output is not None and names_a_folder(args.output)
            if args.resume and not to_folder:
                raise MopError("--resume goes on with a folder of frames: give -o DIR/")
            scheduler = _scheduler(args, to_folder)
            refuse_overwrites(_program_inputs(args.input, instructions),
                              [("-o", args.output, to_folder), ("--ids", args.ids, True),
                               ("--dump-state", args.dump_state, False)])
            pictures: Pictures | None = None
            dump = None
            vm = VM(overrides=overrides, limits=_vm_limits(args))
            with ExitStack() as stack:
                sinks: list[FrameSink] = []
                if args.dump_state is not None:
                    dump = stack.enter_context(StateDump(args.dump_state))
                    sinks.append(dump)
                if args.output is not None or args.ids is not None:
                    shown = _frames_shown(instructions, first, last)
                    writer = _resumable(args, instructions, to_folder) if args.resume else (
                        picture_writer(args.output, args.fps) if args.output else None)
                    if isinstance(writer, SinglePng) and shown > 1:
                        raise MopError(f"'{args.output}' holds one picture, but {shown} frames would be drawn: write a "
                                       "folder (out/), a .gif or an .mp4, or pick one frame with --frames N:N")
                    if writer is not None:
                        stack.enter_context(writer)
                    ids = stack.enter_context(IdFrames(args.ids)) if args.ids else None
                    shading = args.shading.upper() if args.shading else None
                    pictures = Pictures(writer, ids, shading=shading)
                    sinks.append(pictures)
                # --resume is refused without -o DIR/, so there is a writer that knows what is done.
                done = frozenset(writer.done) if args.resume and writer is not None else frozenset()
                to_draw = _frames_shown(instructions, first, last) - len(done)
                workers = _workers(args.jobs, to_draw, to_draw * _pixels(instructions, overrides)
                                   if _shares_out(pictures) else 0) if sinks else 1
                drawing: Pictures | Gather | None = pictures  # what draws the pictures: here, or the workers
                if sinks and (workers > 1 or scheduler):
                    from .runtime.parallel import Gather, Workers, job_for, picture_kind, queued

                    kind = picture_kind(pictures and pictures.writer)
                    # A plain PNG folder's frames are written by the workers of this machine themselves.
                    folder = pictures.writer if pictures is not None else None
                    written = folder.written_by_workers() if type(folder) is PngFrames and not scheduler else None
                    has_ids = bool(pictures and pictures.ids)
                    job = job_for(instructions, args.input, inherit=not scheduler, overrides=overrides,
                                  shading=pictures and pictures.shading, first=first, last=last, picture=kind,
                                  ids=has_ids, dump=dump is not None, workers=workers, skip=done,
                                  limits=_vm_limits(args), written=written,
                                  queue=queued(kind, _pixels(instructions, overrides), has_ids, written is not None))
                    if scheduler:
                        take = _on_cluster(args, scheduler, stack, job, instructions, pictures and pictures.writer)
                        workers = 1
                    else:
                        pool = Workers(job)
                        stack.push(pool)  # before it starts: a signal at the end of its start still stops its workers
                        take = pool.__enter__().take
                    gather = Gather(take, pictures and pictures.writer, pictures and pictures.ids, dump)
                    drawing = gather if pictures is not None else None
                    sinks = [gather]
                if drawing is not None:  # after the workers: its thread would keep them from being forked
                    drawing.progress = stack.enter_context(_progress(shown))
                vm.sink = FrameRange(Fanout(*sinks), first, last, skip=done) if sinks else None
                vm.run_program(instructions, args.input)
                if contacts is not None:
                    _say_warnings(program.warnings + contacts.found())
                    said = True
                _say_limit_warnings(vm, args.werror)
                if drawing is not None and drawing.count == 0 and not done:
                    # Leaving the block with an error writes none of the outputs.
                    option, target = ("-o", args.output) if args.output is not None else ("--ids", args.ids)
                    raise _nothing_to_draw(args.input, option, target, vm.frame_number, first, last)
                ran = perf_counter()
        except MopError:
            if not said:  # what one process would have said before the error
                _say_warnings(program.warnings + _found_aside(contacts))
                said = True
            raise
        finally:
            if not said:  # stopped: the warnings found before
                _say_warnings(program.warnings)
    finished = perf_counter()  # the writers have finished their files
    _say_what_ran(args, vm.frame_number, len(instructions), drawing, dump, to_folder)
    if args.timings:
        spent = dict(drawing.seconds) if drawing else {"posing": 0.0, "rendering": 0.0, "encoding": 0.0}
        spent["encoding"] += finished - ran
        rows = [("compile" if args.input.suffix == ".mop" else "read", compiled - started), *spent.items()]
        rows.append(("the VM and the rest", (finished - started) - sum(t for _, t in rows)))
        rows.append(("total", finished - started))
        for name, seconds in rows:
            print(f"{name:20s} {seconds:8.2f} s", file=sys.stderr)
        if workers > 1:  # posing and rendering above are the seconds of all of them, added up
            print(f"{'workers':20s} {workers:8d}", file=sys.stderr)
    return 0


def _say_limit_warnings(vm, werror: bool) -> None:
    """Under --limits warning, what the VM found, after the run; an error
    instead under --werror, so that nothing is written."""
    from .runtime.errors import MopErrors

    found = vm.limits.warnings() if vm.limits.mode == "warning" else []
    if found and werror:
        raise MopErrors(found + [MopError(f"{len(found)} warning{'s' if len(found) != 1 else ''}, and --werror "
                                          "makes warnings errors")])
    if found:
        _say(MopErrors(found).format())


def _scheduler(args, to_folder: bool) -> str | None:
    """The Dask scheduler to render on (--scheduler, else $MOPC_SCHEDULER), or None."""
    from .runtime.cluster import ENVIRONMENT, INSTALL

    scheduler = args.scheduler or os.environ.get(ENVIRONMENT) or None
    if args.shared_folder and (not scheduler or not to_folder or args.resume):
        raise MopError("--shared-folder lets the workers of a cluster (--scheduler) write the frames of "
                       "-o DIR/ themselves, without --resume")
    if scheduler:
        try:
            import distributed  # noqa: F401
        except ImportError:
            raise MopError(f"--scheduler renders on a Dask cluster, and Dask is not installed: {INSTALL}") from None
    return scheduler


def _on_cluster(args, scheduler: str, stack, job, instructions, writer):
    """Where the frames come from on a Dask cluster (runtime/cluster.py)."""
    from .runtime.cluster import ClusterFrames, client_for, drop_partial, ship

    folder = None
    if args.shared_folder:
        folder = os.path.abspath(writer.staging)
        stack.callback(drop_partial, writer.staging)
    client = stack.enter_context(client_for(scheduler))
    shipped = ship(job, _program_inputs(args.input, instructions), folder)
    frames = _frames_shown(instructions, args.frames[0], args.frames[1])
    return stack.enter_context(ClusterFrames(client, shipped, frames)).take


def _resumable(args, instructions, to_folder: bool):
    """The writer of `-o DIR/ --resume` (runtime/resume.py)."""
    from .runtime.bytecode import encode
    from .runtime.resume import ResumableFrames, identity

    if args.ids is not None or args.dump_state is not None:
        raise MopError("--resume draws only the frames -o DIR/ lacks, but --ids and --dump-state want every "
                       "frame: write them in a run of their own")
    options = {"size": args.size, "shading": args.shading, "frames": list(args.frames)}
    if args.aa:   # only when given, so folders begun before --aa existed still resume
        options["aa"] = True
    if args.subdivide is not None:   # absent from the manifests of renders made before the option was
        options["subdivide"] = args.subdivide
    ident = identity(encode(instructions), _program_inputs(args.input, instructions)[1:], options, __version__)
    return ResumableFrames(args.output, ident)


def _picture_overrides(args) -> dict:
    """The settings the command line holds over the program's: --size, --subdivide, --aa."""
    overrides: dict = {"width": args.size[0], "height": args.size[1]} if args.size else {}
    if args.subdivide is not None:
        overrides["subdivide"] = args.subdivide
    if args.aa:
        overrides["antialias"] = True
    return overrides


def _found_aside(contacts) -> list:
    """What the contact check aside found, or nothing if it failed too."""
    try:
        return contacts.found()
    except MopError:
        return []


def _has_workers(args) -> bool:
    """Whether the frames will be drawn by worker processes of this machine,
    as known before the compile: with `--jobs N`, N > 1. `--jobs auto`
    decides once it knows the film, and checks contacts in the compile, as
    one process does: the check aside would start a process for every run,
    the many short ones too."""
    from .runtime.cluster import ENVIRONMENT

    draws = args.output is not None or args.ids is not None or args.dump_state is not None
    local = not (args.scheduler or os.environ.get(ENVIRONMENT))
    return draws and local and args.jobs != "auto" and args.jobs > 1


def _workers(jobs: int | str, frames: int, work: int) -> int:
    """How many worker processes draw the film: `--jobs auto` takes every
    core, but no more than gives each worker two runs of frames, and none
    for a film whose drawing (`work`: frames × pixels) is too little to
    repay starting them (runtime/parallel.py, AUTO_WORK)."""
    from .runtime.parallel import AUTO_WORK, RUN, cores

    if isinstance(jobs, int):  # else "auto", the one word _jobs takes
        return jobs
    if work < AUTO_WORK:
        return 1
    return max(1, min(cores(), frames // (2 * RUN)))


def _shares_out(pictures) -> bool:
    """Whether workers would take the most of a frame's cost off `mopc`:
    drawing it and compressing or converting it for a folder of frames, a
    movie, the id buffers. A GIF's frames are quantised and compressed in
    `mopc`, in order, so workers would only draw them; a run that only dumps
    the state draws nothing."""
    from .runtime.parallel import picture_kind

    return pictures is not None and picture_kind(pictures.writer) != "rgb"


def _pixels(instructions, overrides: dict) -> int:
    """The pixels of the film's largest picture: --size, else the largest
    RESOLUTION the program gives, else the default size."""
    from .runtime.camera import DEFAULT_HEIGHT, DEFAULT_WIDTH

    if "width" in overrides:
        return overrides["width"] * overrides["height"]
    sizes = [int(i.args[0]) * int(i.args[1]) for i in instructions.where("RESOLUTION")]
    return max(sizes, default=DEFAULT_WIDTH * DEFAULT_HEIGHT)


def _say_what_ran(args, frames: int, instructions: int, pictures, dump, to_folder: bool) -> None:
    """Where `run` wrote each output; without -o, what it did instead."""
    if args.output is not None and args.resume:
        kept = len(pictures.writer.done)
        _wrote(args.output, f"{_count(pictures.count + kept, 'frame')}: {pictures.count:,} drawn now, "
                            f"{kept:,} there already", folder=True)
    elif args.output is not None:
        _wrote(args.output, _count(pictures.count, "frame"), folder=to_folder)
    else:
        _say(f"{args.input}: {_count(frames, 'frame')}, {_count(instructions, 'instruction')}; "
             "nothing drawn (give -o FILM.mp4)")
    if args.ids is not None:
        _wrote(args.ids, _count(pictures.count, "id buffer"), folder=True)
    if dump is not None:
        _wrote(args.dump_state, _count(dump.count, "frame"))


def _progress(total: int):
    """A progress bar on standard error, shown only when a render takes more
    than a second and standard error is a terminal."""
    from tqdm import tqdm

    return tqdm(total=total, unit="frame", delay=1.0, disable=None, leave=False, dynamic_ncols=True)


def cmd_contact(args) -> int:
    from .runtime.atomic import refuse_overwrites
    from .runtime.contact import ContactSheet, spaced_frames
    from .runtime.vm import VM

    if args.output.suffix.lower() != ".png":
        raise MopError(f"a contact sheet is a PNG picture, not '{args.output}'")
    if args.columns is not None and args.columns < 1:
        raise MopError("--columns must be at least 1")
    instructions = _instructions(args.input, args.werror, _policy(args))
    refuse_overwrites(_program_inputs(args.input, instructions), [("-o", args.output, False)])
    total = _frames_shown(instructions, None, None)
    numbers = spaced_frames(total, args.frames)
    overrides = _picture_overrides(args)
    sheet = ContactSheet(args.output, numbers, columns=args.columns,
                         shading=args.shading.upper() if args.shading else None)
    if args.size:
        sheet.check_size(*args.size)  # before a frame is drawn; RESOLUTION is checked at the first
    with sheet:  # the sheet's file is opened first: an output that cannot be written is said at once
        vm = VM(sink=sheet, overrides=overrides, teletype=lambda line: None, limits=_vm_limits(args))
        vm.run_program(instructions, args.input)
        _say_limit_warnings(vm, args.werror)
        sheet.save()
    _wrote(args.output, f"frame{'s' if len(numbers) > 1 else ''} {', '.join(map(str, numbers))}")
    return 0


def cmd_timeline(args) -> int:
    from .runtime.atomic import refuse_overwrites
    from .timeline import write

    refuse_overwrites([("the program", args.input)], [("-o", args.output, False)])
    compiled = _compile(args.input, args.werror, policy=_policy(args))
    refuse_overwrites(_body_inputs(compiled), [("-o", args.output, False)])
    write(compiled, args.output, **({"depth": args.depth} if args.depth is not None else {}))
    sched = compiled.schedule
    _wrote(args.output, f"{_count(len(sched.instances), 'statement instance')} over {_count(sched.frames, 'frame')}")
    return 0


def cmd_studio(args) -> int:
    from .compile import read_program
    from .studio import missing

    absent = missing()
    if absent:
        print(f"mopc studio needs {', '.join(absent)}: pip install 'mop-lang[studio]'", file=sys.stderr)
        return 1
    if args.input.suffix != ".mop":
        raise MopError(f"the studio shows a MOP program (.mop), not '{args.input}'")
    read_program(args.input)  # a program that cannot be read is said before anything listens
    from .studio.server import serve

    return serve(args.input, port=args.port, fps=args.fps, browser=not args.no_browser)


def cmd_repl(args) -> int:
    from .repl import run

    return run(args.bodies, args.log, overwrite=args.overwrite)


def cmd_compile(args) -> int:
    from .runtime.atomic import atomic_output, refuse_overwrites
    from .runtime.bytecode import decode
    from .emit import count as how_many, stream
    from .runtime.dis import format_instruction

    out = args.output or args.input.with_suffix(".mob" if args.emit == "bytecode" else ".motion")
    to_stdout = str(out) == "-"
    if not to_stdout:
        refuse_overwrites([("the program", args.input)], [("-o", out, False)])
    # Bodies are named relative to where the output will be read from.
    folder = Path.cwd() if to_stdout else (out.parent if str(out.parent) else Path("."))
    compiled = _compile(args.input, args.werror, relative_to=folder.resolve(), policy=_policy(args))
    if not to_stdout:
        refuse_overwrites(_body_inputs(compiled), [("-o", out, False)])
    if args.emit == "bytecode":
        data = compiled.bytecode(origins=args.source_map)
        if to_stdout:
            sys.stdout.buffer.write(data)
            return 0
        with atomic_output(out) as f:
            f.write(data)
        count = len(decode(data, str(out)))
    else:
        # Written as it is made: the text of a long film, not its instructions, is what is held.
        lines = (format_instruction(ins) + "\n" for ins in stream(compiled.schedule, args.source_map))
        if to_stdout:
            sys.stdout.writelines(lines)
            return 0
        with atomic_output(out, "w") as f:
            f.writelines(lines)
        count = how_many(compiled.schedule)[0]
    _wrote(out, f"{_count(compiled.schedule.frames, 'frame')}, {_count(count, 'instruction')}")
    return 0


def cmd_check(args) -> int:
    """Every diagnostic, then a summary line: `prog.mop: 2 errors, 1 warning`,
    or `prog.mop: no problems`."""
    from .compile import analyse, read_program
    from .conflicts import conflict_table
    from .runtime.errors import MopErrors, tally

    result = analyse(read_program(args.input), str(args.input), policy=_policy(args))
    if result.diagnostics:
        _say(MopErrors(result.diagnostics).format())
    if result.conflicts:
        _say(conflict_table(result.conflicts))
    failed = bool(result.errors) or (args.werror and bool(result.warnings))
    werror = " (--werror makes warnings errors)" if failed and not result.errors else ""
    _say(f"{args.input}: {tally(result.diagnostics)}{werror}")
    return 1 if failed else 0


def cmd_new(args) -> int:
    """The starter files come from the package (mop.examples), not from a
    checkout, so that a user who installed a wheel has them too."""
    from importlib.resources import files

    from .examples import STARTER

    if args.folder.exists() and not args.folder.is_dir():
        raise MopError(f"'{args.folder}' is not a folder")
    targets = [args.folder / name for name in STARTER]
    there = [t for t in targets if t.exists() or t.is_symlink()]
    if there:
        raise MopError(f"'{there[0]}' already exists: mopc new writes only files that are not there yet")
    try:
        args.folder.mkdir(parents=True, exist_ok=True)
        for name, target in zip(STARTER, targets):
            with open(target, "xb") as f:
                f.write(files("mop.examples").joinpath(name).read_bytes())
    except OSError as err:
        raise MopError(f"cannot write '{err.filename or args.folder}': {err.strerror or err}") from None
    _wrote(args.folder, ", ".join(STARTER), folder=True)
    return 0


def cmd_asm(args) -> int:
    from .runtime.atomic import atomic_output, refuse_overwrites
    from .runtime.bytecode import encode
    from .runtime.motion import load_motion
    from .runtime.source import read_source

    out = args.output or args.input.with_suffix(".mob")
    instructions = load_motion(read_source(args.input, "MOTION file"), str(args.input))
    # asm reads none of the files the program names, but a run of it will.
    refuse_overwrites(_program_inputs(args.input, instructions), [("-o", out, False)])
    data = encode(instructions)
    with atomic_output(out) as f:
        f.write(data)
    frames = instructions.count("DISPLAY")
    _wrote(out, f"{_count(frames, 'frame')}, {_count(len(instructions), 'instruction')}")
    return 0


def cmd_dis(args) -> int:
    from .runtime.bytecode import read_mob_file
    from .runtime.dis import disassemble

    sys.stdout.write(disassemble(read_mob_file(args.input)))
    return 0


def cmd_fmt(args) -> int:
    from .compile import read_program
    from .format import format_program
    from .runtime.atomic import rewrite

    text = read_program(args.input)
    formatted = format_program(text, str(args.input), style=args.style)
    if args.check:
        if formatted != text:
            print(f"{args.input}: not formatted (mopc fmt -i {args.input} rewrites it)", file=sys.stderr)
            return 1
        return 0
    if args.in_place:
        if formatted == text:
            print(f"{args.input}: already formatted; left as it was", file=sys.stderr)
            return 0
        rewrite(args.input, formatted)  # through a link, into the file it names; never a read-only one
        _wrote(args.input, "formatted")
        return 0
    sys.stdout.write(formatted)
    return 0


def cmd_lsp(args) -> int:
    from .lsp import server

    if args.node_ipc:
        print("mopc lsp: --node-ipc is not supported: Node's IPC channel needs a Node.js server; "
              "use --stdio, --socket=PORT or --pipe=NAME", file=sys.stderr)
        return 1
    if args.socket is None and args.pipe is None:
        server.main()
        return 0
    flag = f"--socket={args.socket}" if args.socket is not None else f"--pipe={args.pipe}"
    if args.socket is not None and not 1 <= args.socket <= 65535:
        print(f"mopc lsp: {flag}: a port is a number from 1 to 65535", file=sys.stderr)
        return 1
    try:
        sock = server.connect_socket(args.socket) if args.socket is not None else server.connect_pipe(args.pipe)
    except OSError as err:
        where = f"127.0.0.1:{args.socket}" if args.socket is not None else args.pipe
        print(f"mopc lsp: {flag}: cannot connect to the editor at {where} ({err.strerror or err})", file=sys.stderr)
        return 1
    server.serve_connection(sock)
    return 0


def main(argv: list[str] | None = None) -> int:
    from .runtime.atomic import stop_on_signals

    args = _parser().parse_args(argv)
    # The servers write no files but whole ones (the studio's retimes are
    # atomic), and a signal may simply end them.
    if args.handler in (cmd_lsp, cmd_studio):
        return _run(args)
    with stop_on_signals():
        return _run(args)


def _run(args) -> int:
    from .runtime.atomic import Stopped

    try:
        return args.handler(args)
    except Stopped as stopped:
        import signal

        sys.stdout.flush()
        print(f"mopc: stopped by {signal.Signals(stopped.signum).name}; no output was left half-written",
              file=sys.stderr)
        return 128 + stopped.signum
    except MopError as err:
        print(err.format(), file=sys.stderr)
        return 1
    except BrokenPipeError:
        # `mopc dis x.mob | head`: the reader has gone, which is not an error.
        sys.stderr.close()
        return 0
    except KeyboardInterrupt:
        return 130
