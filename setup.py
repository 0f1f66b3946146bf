"""Packaging glue that pyproject.toml cannot express: the folders of the design
card (`runtime/`, `grammar/`) install under the single import root `mop`."""
from setuptools import find_packages, setup

packages = find_packages(include=["mop", "mop.*"])
packages += ["mop.runtime"] + [f"mop.runtime.{p}" for p in find_packages("runtime")]
packages += ["mop.grammar"]

setup(
    packages=packages,
    package_dir={"mop": "mop", "mop.runtime": "runtime", "mop.grammar": "grammar"},
    package_data={"mop.grammar": ["*.lark"]},
    cffi_modules=["csrc/build_c.py:raster", "csrc/build_c.py:pose"],
)
