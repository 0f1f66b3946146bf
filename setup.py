"""Packaging glue that pyproject.toml cannot express: the folders of the design
card (`runtime/`, `grammar/`) and `examples/` install under the single import
root `mop`, and the wheel is tagged for the stable ABI.

cffi compiles each C module against the stable ABI (`Py_LIMITED_API`: cffi's
setuptools hook sets `py_limited_api` on every CPython that is not a debug
build, and the modules are named `_raster.abi3.so`), so one build serves this
CPython and every later one. `py_limited_api` below makes the wheel's tag say
so, from the oldest Python that requires-python admits (cp310-abi3).
tests/test_wheel.py checks the tag against requires-python and runs the wheel
on every Python version the classifiers name."""
from setuptools import find_packages, setup

packages = find_packages(include=["mop", "mop.*"])
packages += ["mop.runtime"] + [f"mop.runtime.{p}" for p in find_packages("runtime")]
packages += ["mop.grammar", "mop.examples"]

setup(
    packages=packages,
    package_dir={"mop": "mop", "mop.runtime": "runtime", "mop.grammar": "grammar", "mop.examples": "examples"},
    package_data={"mop.grammar": ["*.lark"], "mop.examples": ["*.body", "*.mop", "*.motion"],
                  "mop.studio": ["static/*"]},  # the studio's page, served from the installed package
    cffi_modules=["csrc/build_c.py:raster", "csrc/build_c.py:pose", "csrc/build_c.py:subdivide"],
    options={"bdist_wheel": {"py_limited_api": "cp310"}},
)
