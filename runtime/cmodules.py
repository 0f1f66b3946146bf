"""MOP's C modules, built by cffi from csrc/ when the project is installed:
loading one, and refusing one built from another version of its header
(whose structs would not match what its Python wrapper writes)."""

from __future__ import annotations

import importlib


def load(module: str, what: str, source: str, abi: int, abi_function: str, abi_constant: str):
    """(ffi, lib) of `mop.runtime.<module>`, checked to have ABI `abi` both
    in the compiled code (`abi_function()`) and in its header (`abi_constant`)."""
    try:
        built = importlib.import_module(f"{__package__}.{module}")
    except ImportError as exc:
        raise ImportError(f"the C {what} mop.runtime.{module} is not built; reinstall the project "
                          f"(`pip install -e .`), which compiles {source} with cffi") from exc
    lib = built.lib
    version = getattr(lib, abi_function)()
    if version != abi or getattr(lib, abi_constant) != abi:
        raise ImportError(f"mop.runtime.{module} has ABI {version}, this wrapper needs {abi}: "
                          "reinstall the project to rebuild it")
    return built.ffi, lib
