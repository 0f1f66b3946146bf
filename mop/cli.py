"""The `mopc` command line: one subcommand a job, user errors reported as
`file:line:col: error: message` with the line and a caret, exit status 1."""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

from . import __version__
from .runtime.errors import MopError


def _frames(text: str) -> tuple[int | None, int | None]:
    m = re.fullmatch(r"\s*(\d*)\s*:\s*(\d*)\s*", text)
    if not m or (m[1] and int(m[1]) < 1) or (m[1] and m[2] and int(m[2]) < int(m[1])):
        raise argparse.ArgumentTypeError("expected A:B with 1 <= A <= B (either may be left out)")
    return (int(m[1]) if m[1] else None, int(m[2]) if m[2] else None)


def _size(text: str) -> tuple[int, int]:
    from .runtime.opcodes import MAX_PIXELS

    m = re.fullmatch(r"(\d+)[xX](\d+)", text.strip())
    if not m or not (1 <= int(m[1]) <= MAX_PIXELS and 1 <= int(m[2]) <= MAX_PIXELS):
        raise argparse.ArgumentTypeError(f"expected WxH, each from 1 to {MAX_PIXELS}")
    return int(m[1]), int(m[2])


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="mopc", description="MOP and MOTION: computer generated movies after Catmull (1972).")
    p.add_argument("--version", action="version", version=f"mopc {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    comp = sub.add_parser("compile", help="compile a MOP program into MOTION bytecode or text")
    comp.add_argument("input", type=Path)
    comp.add_argument("-o", "--output", type=Path,
                      help="where to write (default: the input's name with .mob or .motion; '-' for stdout)")
    comp.add_argument("--emit", choices=("bytecode", "motion"), default="bytecode")
    comp.add_argument("-g", "--source-map", action="store_true",
                      help="record which MOP statements made each instruction")
    comp.set_defaults(handler=cmd_compile)

    chk = sub.add_parser("check", help="report every problem in a MOP program; exit 1 if there are any")
    chk.add_argument("input", type=Path)
    chk.set_defaults(handler=cmd_check)

    run = sub.add_parser("run", help="run a program (.mop, .motion or .mob)")
    run.add_argument("input", type=Path)
    run.add_argument("-o", "--output", type=Path, help="pictures or a movie (OUT.mp4, OUT.gif, DIR/)")
    run.add_argument("--frames", type=_frames, default=(None, None), metavar="A:B", help="only frames A to B")
    run.add_argument("--size", type=_size, metavar="WxH", help="picture size, overriding RESOLUTION")
    run.add_argument("--dump-state", type=Path, metavar="FILE.jsonl", help="write every frame's state as JSON lines")
    run.set_defaults(handler=cmd_run)

    asm = sub.add_parser("asm", help="assemble MOTION text into bytecode")
    asm.add_argument("input", type=Path)
    asm.add_argument("-o", "--output", type=Path, help="OUT.mob (default: the input's name with .mob)")
    asm.set_defaults(handler=cmd_asm)

    dis = sub.add_parser("dis", help="disassemble bytecode into MOTION text")
    dis.add_argument("input", type=Path)
    dis.set_defaults(handler=cmd_dis)
    return p


def cmd_run(args) -> int:
    from .runtime.sinks import FrameRange, StateDump
    from .runtime.vm import VM

    if args.output is not None:
        raise MopError("pictures and movies (-o) are not available yet: the renderer comes in a later "
                       "version; use --dump-state FILE.jsonl to see every frame's state")
    first, last = args.frames
    overrides = {"width": args.size[0], "height": args.size[1]} if args.size else {}
    def execute(vm: VM) -> None:
        if args.input.suffix == ".mop":
            from .compile import compile_file

            vm.execute(compile_file(args.input).instructions(origins=True), args.input)
        else:
            vm.run_file(args.input)

    if args.dump_state is None:
        execute(VM(overrides=overrides))
        return 0
    with StateDump(args.dump_state) as dump:
        execute(VM(sink=FrameRange(dump, first, last), overrides=overrides))
    return 0


def cmd_compile(args) -> int:
    from .compile import compile_file
    from .runtime.atomic import atomic_output
    from .runtime.dis import disassemble

    out = args.output or args.input.with_suffix(".mob" if args.emit == "bytecode" else ".motion")
    to_stdout = str(out) == "-"
    # Bodies are named relative to where the output will be read from.
    folder = Path.cwd() if to_stdout else (out.parent if str(out.parent) else Path("."))
    compiled = compile_file(args.input, relative_to=folder.resolve())
    if args.emit == "bytecode":
        data = compiled.bytecode(origins=args.source_map)
        if to_stdout:
            sys.stdout.buffer.write(data)
            return 0
        with atomic_output(out) as f:
            f.write(data)
    else:
        text = disassemble(compiled.instructions(origins=args.source_map))
        if to_stdout:
            sys.stdout.write(text)
            return 0
        with atomic_output(out, "w") as f:
            f.write(text)
    return 0


def cmd_check(args) -> int:
    from .compile import compile_file

    compile_file(args.input)
    return 0


def cmd_asm(args) -> int:
    from .runtime.atomic import atomic_output
    from .runtime.bytecode import encode
    from .runtime.motion import read_motion_file

    data = encode(read_motion_file(args.input))
    with atomic_output(args.output or args.input.with_suffix(".mob")) as f:
        f.write(data)
    return 0


def cmd_dis(args) -> int:
    from .runtime.bytecode import read_mob_file
    from .runtime.dis import disassemble

    sys.stdout.write(disassemble(read_mob_file(args.input)))
    return 0


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        return args.handler(args)
    except MopError as err:
        print(err.format(), file=sys.stderr)
        return 1
    except BrokenPipeError:
        # `mopc dis x.mob | head`: the reader has gone, which is not an error.
        sys.stderr.close()
        return 0
    except KeyboardInterrupt:
        return 130
