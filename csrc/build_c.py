"""The cffi builds of MOP's C modules: `setup.py` names this file's `raster`,
`pose` and `subdivide` in `cffi_modules`, so `pip install .` (or `pip
install -e .`) compiles csrc/raster.c into the extension `mop.runtime._raster`,
csrc/pose.c into `mop.runtime._pose` and csrc/subdivide.c into
`mop.runtime._subdivide`. Never run it by hand.

The declarations cffi sees are in the .cdef files, beside the
headers that document them. `MOP_ASAN=1` in the environment builds with
AddressSanitizer and UBSan (`make asan`); `MOP_NO_SIMD=1` builds the
renderer's scalar code, which CPUs without SSE2 get, on any CPU (`make
scalar`). The flavour is written into the generated source, so switching it
always recompiles."""

from __future__ import annotations

import os
from pathlib import Path

from cffi import FFI

HERE = Path(__file__).resolve().parent
# setuptools wants sources relative to the project root, where pip runs setup.py.
SOURCE_DIR = os.path.relpath(HERE, Path.cwd()) if HERE.is_relative_to(Path.cwd()) else str(HERE)

ASAN = os.environ.get("MOP_ASAN", "") not in ("", "0")
NO_SIMD = os.environ.get("MOP_NO_SIMD", "") not in ("", "0")
FLAVOUR = ("asan" if ASAN else "release") + (", no SIMD" if NO_SIMD else "")

# -O2 without -march=native: the wheel must run on any x86-64 (or arm64) CPU.
# Contraction into fused multiply-adds is off so that every product is
# rounded the same way wherever the compiler inlines it and whichever CPU
# runs it: shared edges must agree bit for bit, and so must poses.
COMPILE_ARGS = ["-O2", "-std=c99", "-ffp-contract=off", "-Wall", "-Wextra", "-Wno-unused-parameter"]
LINK_ARGS: list[str] = []
if ASAN:
    sanitize = ["-fsanitize=address,undefined,float-cast-overflow", "-fno-sanitize-recover=all",
                "-fno-omit-frame-pointer"]
    COMPILE_ARGS = ["-O1", "-g", "-std=c99", "-ffp-contract=off", *sanitize]
    LINK_ARGS = sanitize


def extension(module: str, stem: str) -> FFI:
    """The builder of `module` from csrc/<stem>.c, <stem>.h and <stem>.cdef.
    <stem>.c is the one source: it includes the files csrc/<stem>_*.c and
    <stem>_*.h of its stages (one translation unit, so the compiler inlines
    across them), which are listed as dependencies so that editing any of
    them rebuilds the module."""
    depends = [f"{stem}.h", *sorted(p.name for p in HERE.glob(f"{stem}_*.[ch]"))]
    builder = FFI()
    builder.cdef((HERE / f"{stem}.cdef").read_text(encoding="utf-8"))
    builder.set_source(
        module,
        f'/* build flavour: {FLAVOUR} */\n#include "{stem}.h"\n',
        sources=[os.path.join(SOURCE_DIR, f"{stem}.c")],
        include_dirs=[SOURCE_DIR],
        depends=[os.path.join(SOURCE_DIR, name) for name in depends],
        define_macros=[("MOP_NO_SIMD", "1")] if NO_SIMD else [],
        extra_compile_args=COMPILE_ARGS,
        extra_link_args=LINK_ARGS,
    )
    return builder


raster = extension("mop.runtime._raster", "raster")
pose = extension("mop.runtime._pose", "pose")
subdivide = extension("mop.runtime._subdivide", "subdivide")
