"""The cffi build of the C pose: `setup.py` names this file's `ffibuilder` in
`cffi_modules`, so `pip install .` (or `pip install -e .`) compiles
csrc/pose.c into the extension `mop.runtime._pose`. Never run it by hand.

The declarations cffi sees are in pose.cdef, beside the header that documents
them. `MOP_ASAN=1` in the environment builds with AddressSanitizer and UBSan
(`make asan`); the flavour is written into the generated source, so switching it
always recompiles."""

from __future__ import annotations

import os
from pathlib import Path

from cffi import FFI

HERE = Path(__file__).resolve().parent
# setuptools wants sources relative to the project root, where pip runs setup.py.
SOURCE_DIR = os.path.relpath(HERE, Path.cwd()) if HERE.is_relative_to(Path.cwd()) else str(HERE)

ASAN = os.environ.get("MOP_ASAN", "") not in ("", "0")

# The renderer's policy (build_raster.py): -O2 without -march=native, so the
# wheel runs on any x86-64 (or arm64) CPU, and no contraction into fused
# multiply-adds, so that a pose is rounded the same way wherever the compiler
# inlines a product and whichever CPU runs it.
COMPILE_ARGS = ["-O2", "-std=c99", "-ffp-contract=off", "-Wall", "-Wextra", "-Wno-unused-parameter"]
LINK_ARGS: list[str] = []
if ASAN:
    sanitize = ["-fsanitize=address,undefined,float-cast-overflow", "-fno-sanitize-recover=all",
                "-fno-omit-frame-pointer"]
    COMPILE_ARGS = ["-O1", "-g", "-std=c99", "-ffp-contract=off", *sanitize]
    LINK_ARGS = sanitize

ffibuilder = FFI()
ffibuilder.cdef((HERE / "pose.cdef").read_text(encoding="utf-8"))
ffibuilder.set_source(
    "mop.runtime._pose",
    f'/* build flavour: {"asan" if ASAN else "release"} */\n#include "pose.h"\n',
    sources=[os.path.join(SOURCE_DIR, "pose.c")],
    include_dirs=[SOURCE_DIR],
    depends=[os.path.join(SOURCE_DIR, "pose.h")],
    extra_compile_args=COMPILE_ARGS,
    extra_link_args=LINK_ARGS,
)
