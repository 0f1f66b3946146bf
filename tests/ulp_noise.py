"""A pytest plugin that makes this machine's floating point look like another
CPU's: `pytest -p tests.ulp_noise`.

numpy computes float64 sin, cos, exp, power and the other transcendental
functions with other code on a CPU with AVX-512 than on one without, and its
OpenBLAS picks kernels per CPU; the answers differ in the last bit or two.
OPENBLAS_CORETYPE swaps in the BLAS kernels of older CPUs, but no setting
makes a machine without AVX-512 run the AVX-512 code (docs/testing.md). This
plugin stands in for it: it moves the answers of those functions, and of
np.linalg's solve, inv, lstsq and norm, by up to one ulp — the same way for
the same input, as another implementation would. A test that fails under it
depends on the last bits of a result.

`MOP_ULP_SEED=n` picks another way of moving them. Products written with `@`
cannot be intercepted: run under a few OPENBLAS_CORETYPE values for those.
Answers with a short mantissa (cos 0 = 1, 2**2 = 4, norm((3, 4)) = 5) are left
alone: every accurate implementation gives those exactly. Many tests run
`mopc` in a process of its own, as a user does; those processes load this
module too, through a sitecustomize put first on PYTHONPATH.
"""

from __future__ import annotations

import atexit
import functools
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

TRANSCENDENTAL = ("sin", "cos", "tan", "arcsin", "arccos", "arctan", "arctan2", "sinh", "cosh", "tanh",
                  "arcsinh", "arccosh", "arctanh", "exp", "exp2", "expm1", "log", "log2", "log10", "log1p",
                  "cbrt", "power")
_MIX = np.uint64(0x9E3779B97F4A7C15 ^ int(os.environ.get("MOP_ULP_SEED", "1")))
_LOW_BITS = np.uint64(2**32 - 1)


def moved(result, key):
    """`result` with each float64 element moved by −1, 0 or +1 ulp, chosen by
    the bits of `key` (an array of the same shape)."""
    r = np.asarray(result)
    if r.dtype != np.float64 or r.size == 0:
        return result
    k = np.broadcast_to(np.asarray(key, dtype=np.float64), r.shape).ravel()
    choice = ((k.view(np.uint64) * _MIX >> np.uint64(61)) % np.uint64(3)).reshape(r.shape)
    exact = ~np.isfinite(r) | (r.ravel().view(np.uint64) & _LOW_BITS == 0).reshape(r.shape)
    out = np.where(choice == 1, np.nextafter(r, np.inf), np.where(choice == 2, np.nextafter(r, -np.inf), r))
    out = np.where(exact, r, out)
    if isinstance(result, np.ndarray) and result.ndim:
        if not result.flags.writeable:
            return result
        result[...] = out
        return result
    return np.float64(out[()])


def _ufunc(original):
    @functools.wraps(original)
    def f(*args, **kwargs):
        result = original(*args, **kwargs)
        try:
            key = np.asarray(args[0], dtype=np.float64)
            if len(args) > 1:
                key = key + 0.5 * np.asarray(args[1], dtype=np.float64)
            key = np.broadcast_to(key, np.shape(result))
        except (TypeError, ValueError):
            return result
        return moved(result, key)

    for attribute in ("reduce", "accumulate", "outer", "at", "nin", "nout", "types", "identity"):
        setattr(f, attribute, getattr(original, attribute))
    return f


def _linalg(original):
    @functools.wraps(original)
    def f(*args, **kwargs):
        result = original(*args, **kwargs)
        if isinstance(result, tuple):  # lstsq: the solution, then its diagnostics
            return (moved(np.array(result[0]), result[0] * 3.0), *result[1:])
        return moved(np.array(result) if np.ndim(result) else result, np.asarray(result) * 3.0)

    return f


for _name in TRANSCENDENTAL:
    setattr(np, _name, _ufunc(getattr(np, _name)))
for _name in ("solve", "inv", "lstsq", "norm"):
    setattr(np.linalg, _name, _linalg(getattr(np.linalg, _name)))


def pytest_configure(config):
    folder = Path(tempfile.mkdtemp(prefix="mop-ulp-noise-"))
    atexit.register(shutil.rmtree, folder, ignore_errors=True)
    # Loaded by file, not as `tests.ulp_noise`: a child must not find the
    # checkout's packages first (the wheel's tests run an installed copy).
    (folder / "sitecustomize.py").write_text(
        "import importlib.util\n"
        "try:\n"
        f"    spec = importlib.util.spec_from_file_location('mop_ulp_noise', {str(Path(__file__).resolve())!r})\n"
        "    spec.loader.exec_module(importlib.util.module_from_spec(spec))\n"
        "except ImportError:  # a Python without numpy has nothing to move\n"
        "    pass\n", encoding="utf-8")
    os.environ["PYTHONPATH"] = os.pathsep.join([str(folder), *filter(None, [os.environ.get("PYTHONPATH")])])
