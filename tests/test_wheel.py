"""MOP as people who never clone the repository get it: the sdist and the
wheel that `python -m build` makes (the wheel is built from the sdist, so the
sdist is shown to be complete), installed with pip into a new virtual
environment, its dependencies from the package index.

The wheel is one for every supported Python: its C modules are built for the
stable ABI (setup.py says how), so it is tagged cp310-abi3 and is run here on
each Python version that the classifiers name. The sdist carries the docs,
the examples and the whole test suite, so that `pytest` runs from it against
the installed wheel.

Slow (a build and a few environments, a minute or more each): `make test`
runs it with the rest."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import sysconfig
import tarfile
import warnings
import zipfile
from dataclasses import dataclass
from email.parser import HeaderParser
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import mop

from .conftest import ROOT


@dataclass
class Dist:
    wheel: Path
    sdist: Path
    sources: set[str]  # the files the sdist must carry, as they were when it was built


@dataclass
class Env:
    """A virtual environment with the wheel installed, as its user has it."""
    root: Path

    @property
    def bin(self) -> Path:
        return self.root / "bin"

    def environ(self) -> dict[str, str]:
        # What activating the environment does: its bin first on PATH.
        env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
        env["PATH"] = f"{self.bin}{os.pathsep}{env.get('PATH', '')}"
        env["VIRTUAL_ENV"] = str(self.root)
        return env

    def run(self, *args: str | Path, cwd: Path) -> subprocess.CompletedProcess:
        assert not cwd.resolve().is_relative_to(ROOT), "run it where nothing of the checkout can be found"
        command = [str(self.bin / str(args[0])), *map(str, args[1:])]
        return subprocess.run(command, cwd=cwd, env=self.environ(), capture_output=True, text=True, timeout=900)


def run(command: list, **kwargs) -> subprocess.CompletedProcess:
    r = subprocess.run(list(map(str, command)), capture_output=True, text=True, timeout=900, **kwargs)
    assert r.returncode == 0, f"{' '.join(map(str, command))} failed:\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}"
    return r


def pyproject() -> str:
    return (ROOT / "pyproject.toml").read_text(encoding="utf-8")


def oldest_python() -> tuple[int, int]:
    m = re.search(r'^requires-python = ">=(\d+)\.(\d+)"$', pyproject(), re.MULTILINE)
    assert m, "requires-python is a lower bound"
    return int(m[1]), int(m[2])


def classified_pythons() -> list[tuple[int, int]]:
    found = re.findall(r'"Programming Language :: Python :: (\d+)\.(\d+)"', pyproject())
    return sorted((int(a), int(b)) for a, b in found)


def interpreter(version: tuple[int, int]) -> Path | None:
    """A CPython of that version on this machine: on PATH, or one that pyenv
    keeps (its shims answer only for the versions selected)."""
    name = f"python{version[0]}.{version[1]}"
    candidates = [shutil.which(name)]
    pyenv = shutil.which("pyenv")
    if pyenv:
        root = subprocess.run([pyenv, "root"], capture_output=True, text=True).stdout.strip()
        candidates += sorted(Path(root, "versions").glob(f"{version[0]}.{version[1]}.*/bin/{name}"), reverse=True)
    for candidate in candidates:
        if candidate is None:
            continue
        r = subprocess.run([str(candidate), "-c", "import sys; print(sys.implementation.name, *sys.version_info[:2])"],
                           capture_output=True, text=True)
        if r.returncode == 0 and r.stdout.split() == ["cpython", str(version[0]), str(version[1])]:
            return Path(candidate)
    return None


def make_env(python: Path, root: Path, wheel: Path, extras: str = "") -> Env:
    run([python, "-m", "venv", root])
    run([root / "bin" / "python", "-m", "pip", "install", "--quiet", f"{wheel}{extras}"])
    return Env(root)


# The folders the sdist carries whole (MANIFEST.in grafts them), and what it
# leaves out of them.
SHIPPED = ("docs", "examples", "tests", "csrc", "grammar", "runtime", "mop", "editors", "benchmarks")
NOT_SHIPPED = re.compile(r"(^|/)(__pycache__|node_modules|\.pytest_cache|\.hypothesis)(/|$)|\.(pyc|so|actual|vsix)$"
                         r"|^editors/vscode/dist/")


def shipped(folder: str) -> set[str]:
    found = set()
    for path in (ROOT / folder).rglob("*"):
        name = path.relative_to(ROOT).as_posix()
        if path.is_file() and not NOT_SHIPPED.search(name):
            found.add(name)
    return found


@pytest.fixture(scope="module")
def dist(tmp_path_factory) -> Dist:
    out = tmp_path_factory.mktemp("dist")
    sources = set().union(*(shipped(folder) for folder in SHIPPED))
    run([sys.executable, "-m", "build", "--outdir", out, ROOT])
    wheels, sdists = list(out.glob("*.whl")), list(out.glob("*.tar.gz"))
    assert len(wheels) == 1 and len(sdists) == 1, sorted(p.name for p in out.iterdir())
    return Dist(wheels[0], sdists[0], sources)


@pytest.fixture(scope="module")
def env(dist, tmp_path_factory) -> Env:
    """The wheel with its test extras, on the Python that runs the tests."""
    return make_env(Path(sys.executable), tmp_path_factory.mktemp("venv") / "env", dist.wheel, "[dev]")


def start_a_film(env: Env, work: Path) -> np.ndarray:
    """What a new user does first: a folder, a check, one frame. Returns the frame."""
    r = env.run("mopc", "new", "proj", cwd=work)
    assert r.returncode == 0, r.stderr
    assert r.stdout == "" and r.stderr == ("wrote proj/ (flaps.body, hand.body, first.mop, figure2.mop, "
                                           "hand-minute.mop)\n")
    r = env.run("mopc", "check", "proj/first.mop", cwd=work)
    assert (r.returncode, r.stdout, r.stderr) == (0, "", "proj/first.mop: no problems\n")
    r = env.run("mopc", "run", "proj/first.mop", "--frames", "24:24", "-o", "still.png", cwd=work)
    assert r.returncode == 0, r.stderr
    with Image.open(work / "still.png") as picture:
        assert picture.format == "PNG" and picture.size == (320, 240)  # first.mop's RESOLUTION
        return np.asarray(picture.convert("RGB"))


def assert_the_hand_is_drawn(frame: np.ndarray) -> None:
    background = frame[0, 0]
    drawn = np.any(frame != background, axis=2)
    assert 0.05 < drawn.mean() < 0.9, f"{drawn.mean():.1%} of the picture is drawn"
    shades = {tuple(px) for px in frame[drawn]}
    assert len(shades) > 50, "smooth shading gives many shades"


# ---------------------------------------------------------------- the wheel

def test_one_wheel_serves_every_python_from_the_oldest_supported(dist):
    major, minor = oldest_python()
    platform = sysconfig.get_platform().replace("-", "_").replace(".", "_")
    assert dist.wheel.name == f"mop_lang-{mop.__version__}-cp{major}{minor}-abi3-{platform}.whl"
    with zipfile.ZipFile(dist.wheel) as whl:
        names = whl.namelist()
        metadata = HeaderParser().parsestr(whl.read(f"mop_lang-{mop.__version__}.dist-info/METADATA").decode())
        tags = whl.read(f"mop_lang-{mop.__version__}.dist-info/WHEEL").decode()
    assert sorted(n for n in names if n.endswith(".so")) == ["mop/runtime/_pose.abi3.so", "mop/runtime/_raster.abi3.so",
                                                             "mop/runtime/_subdivide.abi3.so"]
    assert f"Tag: cp{major}{minor}-abi3-{platform}" in tags.splitlines()
    # The version is written once, in mop/__init__.py; the metadata takes it from there.
    assert metadata["Version"] == mop.__version__
    assert metadata["Requires-Python"] == f">={major}.{minor}"
    assert metadata["License-Expression"] == "MIT"
    assert f"Programming Language :: Python :: {major}.{minor}" in metadata.get_all("Classifier")
    # What `mopc new` copies travels inside the package.
    for name in ("flaps.body", "hand.body", "first.mop", "figure2.mop", "hand-minute.mop"):
        assert f"mop/examples/{name}" in names
    for grammar in ("body", "mop", "motion"):
        assert f"mop/grammar/{grammar}.lark" in names
    # The studio's page is served from the installed package.
    for page in ("index.html", "studio.js", "studio.css"):
        assert f"mop/studio/static/{page}" in names


def test_the_wheel_works_outside_the_checkout(env, tmp_path):
    r = env.run("python", "-c", "import mop, mop.runtime._raster as r; print(mop.__file__); print(r.__file__)",
                cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    for where in r.stdout.split():
        assert Path(where).is_relative_to(env.root), where
    r = env.run("mopc", "--version", cwd=tmp_path)
    assert r.stdout == f"mopc {mop.__version__}\n"
    assert_the_hand_is_drawn(start_a_film(env, tmp_path))


def test_the_same_wheel_on_every_python_the_classifiers_name(dist, env, tmp_path):
    here = tmp_path / "here"
    here.mkdir()
    reference = start_a_film(env, here)
    others = [v for v in classified_pythons() if v != sys.version_info[:2]]
    assert others, "the classifiers name more than one Python"
    # A machine may lack some of them: the wheel's abi3 tag (tested above) is
    # the claim; trying it on every Python this machine has is the proof, and
    # the machines of this project have had all of them.
    found = [v for v in others if interpreter(v) is not None]
    missing = [f"{a}.{b}" for a, b in others if (a, b) not in found]
    if missing:
        warnings.warn(f"no CPython {', '.join(missing)} on this machine to try the wheel on", stacklevel=1)
    for version in found:
        name = f"{version[0]}.{version[1]}"
        other = make_env(interpreter(version), tmp_path / f"venv-{name}", dist.wheel)
        work = tmp_path / name
        work.mkdir()
        r = other.run("python", "-c", "import sys; print(*sys.version_info[:2])", cwd=work)
        assert r.stdout.split() == [str(version[0]), str(version[1])]
        frame = start_a_film(other, work)
        assert_the_hand_is_drawn(frame)
        # The same C code draws the same picture; numpy's last bits may differ between versions.
        differ = np.any(np.abs(frame.astype(int) - reference.astype(int)) > 8, axis=2)
        assert differ.mean() < 0.01, f"Python {name}: {differ.mean():.2%} of the pixels differ"


# ---------------------------------------------------------------- the sdist

def test_the_sdist_carries_the_docs_the_examples_and_the_whole_suite(dist):
    with tarfile.open(dist.sdist) as sdist:
        top = f"mop_lang-{mop.__version__}/"
        members = {m.name.removeprefix(top) for m in sdist.getmembers() if m.isfile()}
    missing = dist.sources - members
    assert not missing, f"the sdist lacks {sorted(missing)[:10]}"
    assert {"tests/conftest.py", "tests/golden/err_nothing_loaded/expected.diagnostics", "docs/tutorial.md",
            "examples/make_hand.py", "pyproject.toml", "setup.py", "MANIFEST.in", "LICENSE", "README.md"} <= members
    assert not any(NOT_SHIPPED.search(m) for m in members), sorted(m for m in members if NOT_SHIPPED.search(m))


def test_pytest_runs_from_the_unpacked_sdist(dist, env, tmp_path):
    with tarfile.open(dist.sdist) as sdist:
        sdist.extractall(tmp_path, filter="data")
    unpacked = tmp_path / f"mop_lang-{mop.__version__}"
    # Collected from the sdist, imported from the installed wheel.
    r = env.run("pytest", "--collect-only", "-q", "-p", "no:cacheprovider", cwd=unpacked)
    assert r.returncode == 0, r.stdout[-3000:]
    collected = re.search(r"^(\d+) tests collected", r.stdout, re.MULTILINE)
    assert collected and int(collected[1]) > 500, r.stdout[-500:]
    # Run for real, those that need the sdist's golden files and examples.
    r = env.run("pytest", "-q", "-p", "no:cacheprovider", "tests/test_golden.py", "tests/test_new.py", cwd=unpacked)
    assert r.returncode == 0, r.stdout[-3000:]
    assert re.search(r"^\d+ passed in ", r.stdout, re.MULTILINE), r.stdout[-500:]
