"""The cffi build of the C renderer: `setup.py` names this file's `ffibuilder`
in `cffi_modules`, so `pip install .` (or `pip install -e .`) compiles
csrc/raster.c into the extension `mop.runtime._raster`. Never run it by hand.

The declarations cffi sees are in raster.cdef, beside the header that documents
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

# -O2 without -march=native: the wheel must run on any x86-64 (or arm64) CPU.
# Contraction into fused multiply-adds is off so that every edge crossing is
# computed the same way wherever the compiler inlines it: shared edges must
# agree bit for bit.
COMPILE_ARGS = ["-O2", "-std=c99", "-ffp-contract=off", "-Wall", "-Wextra", "-Wno-unused-parameter"]
LINK_ARGS: list[str] = []
if ASAN:
    sanitize = ["-fsanitize=address,undefined,float-cast-overflow", "-fno-sanitize-recover=all",
                "-fno-omit-frame-pointer"]
    COMPILE_ARGS = ["-O1", "-g", "-std=c99", "-ffp-contract=off", *sanitize]
    LINK_ARGS = sanitize

ffibuilder = FFI()
ffibuilder.cdef((HERE / "raster.cdef").read_text(encoding="utf-8"))
ffibuilder.set_source(
    "mop.runtime._raster",
    f'/* build flavour: {"asan" if ASAN else "release"} */\n#include "raster.h"\n',
    sources=[os.path.join(SOURCE_DIR, "raster.c")],
    include_dirs=[SOURCE_DIR],
    depends=[os.path.join(SOURCE_DIR, "raster.h")],
    extra_compile_args=COMPILE_ARGS,
    extra_link_args=LINK_ARGS,
)
