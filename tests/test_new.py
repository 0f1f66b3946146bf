"""`mopc new DIR`: a folder to start in, with the paper's flaps, the hand and
the programs the tutorial runs, copied from the package (mop.examples, which
is examples/ installed), so that it works from a wheel as well as from a
checkout. It never replaces a file."""

from __future__ import annotations

import re

from mop.examples import STARTER

from .conftest import EXAMPLES, ROOT, run_mopc

SAID = "wrote film/ (flaps.body, hand.body, first.mop, figure2.mop, hand-minute.mop)\n"


def test_new_makes_a_folder_of_the_examples(tmp_path):
    r = run_mopc("new", "film", cwd=tmp_path)
    assert (r.returncode, r.stdout, r.stderr) == (0, "", SAID)
    made = sorted(p.name for p in (tmp_path / "film").iterdir())
    assert made == sorted(STARTER) == sorted(["flaps.body", "hand.body", "first.mop", "figure2.mop",
                                              "hand-minute.mop"])
    for name in STARTER:  # the examples themselves: there is one copy of each
        assert (tmp_path / "film" / name).read_bytes() == (EXAMPLES / name).read_bytes(), name


def test_the_programs_it_makes_check_clean_where_they_are(tmp_path):
    run_mopc("new", "film", cwd=tmp_path)
    for name in STARTER:
        if name.endswith(".mop"):
            r = run_mopc("check", f"film/{name}", cwd=tmp_path)
            assert (r.returncode, r.stdout, r.stderr) == (0, "", f"film/{name}: no problems\n"), name


def test_new_adds_to_an_existing_folder_and_leaves_its_files(tmp_path):
    (tmp_path / "notes.txt").write_text("mine\n")
    r = run_mopc("new", ".", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stderr == SAID.replace("film/", "./")
    assert (tmp_path / "notes.txt").read_text() == "mine\n"
    assert {p.name for p in tmp_path.iterdir()} == {"notes.txt", *STARTER}


def test_new_replaces_nothing_and_then_writes_nothing(tmp_path):
    (tmp_path / "film").mkdir()
    (tmp_path / "film" / "first.mop").write_text("# my own first program\n")
    r = run_mopc("new", "film", cwd=tmp_path)
    assert (r.returncode, r.stdout) == (1, "")
    assert r.stderr == ("error: 'film/first.mop' already exists: mopc new writes only files that are not there "
                        "yet\n")
    assert [p.name for p in (tmp_path / "film").iterdir()] == ["first.mop"]
    assert (tmp_path / "film" / "first.mop").read_text() == "# my own first program\n"


def test_new_wants_a_folder(tmp_path):
    (tmp_path / "film").write_text("")
    r = run_mopc("new", "film", cwd=tmp_path)
    assert (r.returncode, r.stderr) == (1, "error: 'film' is not a folder\n")
    assert "Traceback" not in r.stderr


def test_setup_ships_every_starter_file():
    setup = (ROOT / "setup.py").read_text(encoding="utf-8")
    patterns = re.search(r'"mop\.examples": \[([^]]*)\]', setup)[1]
    suffixes = {p.strip().strip('"').removeprefix("*") for p in patterns.split(",")}
    for name in STARTER:
        assert any(name.endswith(s) for s in suffixes), f"setup.py's package_data leaves out {name}"
