"""The fuzz targets, as tests.

Under plain pytest (and so in `make test`) each target runs a few seconds of
examples from a fixed seed (`derandomize`, no example database): the same
inputs every run, so a green run stays green and a red one is a real finding.

`make fuzz` runs the same targets for minutes each, with random seeds:
MOP_FUZZ_MINUTES=10 sets the minutes per target, MOP_FUZZ_SEED a seed to
start from (to repeat a campaign). Every input that breaks the promise is
shrunk by hypothesis to its smallest form and saved under tests/fuzz/found/
(the input, and beside it a .txt of what it broke); the campaign goes on,
and the test fails at the end, listing what it found. docs/testing.md says
how to replay a finding."""

from __future__ import annotations

import os
import random
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, Phase, given, seed, settings

from .frames import frames
from .harness import BrokenPromise, bodies_into, minimize, mutated, save, signature
from .targets import body_target, lsp_target, mob_target, mop_target, motion_target, raster_target

# Examples per target in the quick run: a few seconds each on a shared machine.
QUICK = {"body": 25, "motion": 25, "mop": 25, "mob": 40, "lsp": 25, "raster": 150}
TARGETS = {"body": body_target, "motion": motion_target, "mop": mop_target, "mob": mob_target,
           "lsp": lsp_target, "raster": raster_target}
SUFFIX = {"body": ".body", "motion": ".motion", "mop": ".mop", "mob": ".mob", "lsp": ".mop", "raster": ".txt"}


def _strategy(name: str):
    return frames() if name == "raster" else mutated(name)


def _settings(name: str, examples: int, **kw) -> settings:
    # Inputs of bytes are shrunk by minimize(), which also cuts into the seed
    # itself and stops on time; hypothesis's shrinker, which cannot, once
    # spent five minutes on one finding. A frame for the renderer is quick to
    # shrink the usual way.
    phases = list(Phase) if name == "raster" else [Phase.explicit, Phase.generate]
    return settings(max_examples=examples, deadline=None, database=None, report_multiple_bugs=False,
                    suppress_health_check=list(HealthCheck), phases=phases, **kw)


def _property(name: str, folder: Path, last: list, known: frozenset = frozenset()):
    """The target as a function of one example; the last failing example is
    kept in `last` (hypothesis runs the shrunk one last). A failure of a kind
    in `known` (signatures a campaign has found already) passes, so that the
    campaign looks for new ones."""
    target = TARGETS[name]

    def check(example):
        try:
            target(example) if name == "raster" else target(example, folder)
        except Exception as exc:
            if signature(exc) in known:
                return
            last[:] = [example, f"{type(exc).__name__}: {exc}"]
            raise

    return check


@pytest.fixture
def folder(tmp_path: Path) -> Path:
    bodies_into(tmp_path)
    return tmp_path


@pytest.mark.parametrize("name", list(TARGETS))
def test_fuzz_target(name: str, folder: Path):
    minutes = float(os.environ.get("MOP_FUZZ_MINUTES", "0"))
    if minutes > 0:
        _campaign(name, folder, minutes)
        return
    last: list = []
    check = given(_strategy(name))(_settings(name, QUICK[name], derandomize=True)(_property(name, folder, last)))
    try:
        check()
    except Exception as exc:
        example, why = _smallest(name, folder, last, exc, seconds=20)
        raise BrokenPromise(f"{why}\nthe smallest such input found: {example!r}") from exc


def _smallest(name: str, folder: Path, last: list, exc: BaseException, seconds: float):
    """The failing example, made as small as `seconds` allow, and what it broke."""
    if not last:
        return b"", f"{type(exc).__name__}: {exc}"
    example, why = last
    if name == "raster":
        return example, why
    target, kind = TARGETS[name], signature(_again(name, folder, example))

    def fails(candidate: bytes) -> bool:
        try:
            target(candidate, folder)
        except Exception as e:
            return signature(e) == kind
        return False

    small = minimize(example, fails, seconds)
    try:
        target(small, folder)
    except Exception as e:
        why = f"{type(e).__name__}: {e}"
    return small, why


def _again(name: str, folder: Path, example: bytes) -> BaseException:
    try:
        TARGETS[name](example, folder)
    except Exception as e:
        return e
    return BrokenPromise("no longer fails")


def _campaign(name: str, folder: Path, minutes: float) -> None:
    """Batches of examples from fresh seeds until the minutes are up."""
    start = os.environ.get("MOP_FUZZ_SEED")
    rng = random.Random(int(start) if start else None)
    until = time.monotonic() + minutes * 60
    found: list[str] = []
    kinds: set[str] = set()
    batches = 0
    while time.monotonic() < until:
        last: list = []
        batch_seed = rng.randrange(2**32)
        prop = _property(name, folder, last, frozenset(kinds))
        test = seed(batch_seed)(given(_strategy(name))(_settings(name, 100)(prop)))
        batches += 1
        try:
            test()
        except Exception as exc:  # a finding; keep it and go on
            if last:
                kinds.add(signature(exc if name == "raster" else _again(name, folder, last[0])))
            example, why = _smallest(name, folder, last, exc, seconds=90)
            data = example if isinstance(example, bytes) else repr(example).encode()
            path = save(name, data, f"seed {batch_seed}\n{why}", SUFFIX[name])
            found.append(f"{path.name}: {why.splitlines()[0][:300]}")
            print(f"\nfuzz {name}: found {path} ({why.splitlines()[0][:200]})", flush=True)
    print(f"\nfuzz {name}: {batches} batches of up to 100 examples in {minutes:g} min, {len(found)} found",
          flush=True)
    if found:
        raise BrokenPromise(f"{len(found)} inputs broke the promise:\n" + "\n".join(found))
