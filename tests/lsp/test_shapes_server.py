"""The language server knows shapes (docs/bodies.md, "Shapes"): a hover on a
shape's name says whose shape it is and how many points it moves, completion
offers an object's shapes after SHAPE and the object (and in WEIGHT), and
go-to-definition finds the SHAPE line of the body file. Over stdio, as an
editor drives the server, and on the analysis itself."""

from __future__ import annotations

from pathlib import Path

import pytest
from lsprotocol import types
from pytest_lsp import LanguageClient

from mop.lsp.analysis import analyse

from .conftest import GOLDEN, place
from .test_server import complete, doc, hover_text, open_doc, pos

pytestmark = pytest.mark.asyncio(loop_scope="module")

PALM = GOLDEN / "_bodies" / "palm.body"  # PALM with shapes CUPPED (1 point) and SPREAD (2), FINGER with CURLED (2)
PROGRAM = '''\
LOAD "palm.body"
1, 10 SHAPE "PALM", "CUPPED", 1
IN FRAMES 11 TO 20 SHAPE PALM TOWARD SPREAD BY WEIGHT(PALM, CUPPED) / 2
'''
_cases = iter(range(1_000_000))


def folder(client: LanguageClient) -> Path:
    path = client.root / f"shapes{next(_cases)}"
    path.mkdir()
    (path / "palm.body").write_bytes(PALM.read_bytes())
    return path


async def test_hover_on_a_shape_names_its_object_and_its_points(client):
    uri, diagnostics = await open_doc(client, folder(client) / "hover.mop", PROGRAM)
    assert diagnostics == []
    quoted = await hover_text(client, uri, PROGRAM, '"CUPPED"', 2)
    assert quoted == ("**CUPPED** — shape of PALM (palm.body, line 16): moves 1 point of its 5; weight 0 is "
                      "the object as its POINTS give it, 1 the shape")
    bare = await hover_text(client, uri, PROGRAM, "SPREAD", 2)
    assert bare.startswith("**SPREAD** — shape of PALM (palm.body, line 18): moves 2 points of its 5")
    in_query = await hover_text(client, uri, PROGRAM, "CUPPED)", 1)
    assert in_query.startswith("**CUPPED** — shape of PALM")
    statement = await hover_text(client, uri, PROGRAM, "SHAPE", 1)
    assert "frames 1–10 (10 frames), SHAPE PALM toward CUPPED by +1" in statement


async def test_completion_offers_the_objects_shapes_after_the_object(client):
    text = PROGRAM + '21, 30 SHAPE "FINGER", \n'
    uri, _ = await open_doc(client, folder(client) / "complete.mop", text)
    items = await complete(client, uri, text, '"FINGER", \n', 10)
    assert set(items) == {"CURLED"}
    assert items["CURLED"].kind == types.CompletionItemKind.EnumMember
    assert items["CURLED"].detail == "shape of FINGER: 2 points"

    words = PROGRAM + "IN FRAMES 21 TO 30 SHAPE PALM TOWARD \n"
    uri, _ = await open_doc(client, folder(client) / "words.mop", words)
    items = await complete(client, uri, words, "TOWARD \n", 7)
    assert set(items) == {"CUPPED", "SPREAD"}


async def test_go_to_definition_of_a_shape_is_its_line_in_the_body(client):
    path = folder(client)
    uri, _ = await open_doc(client, path / "definition.mop", PROGRAM)
    found = await client.text_document_definition_async(types.DefinitionParams(
        text_document=doc(uri), position=pos(PROGRAM, '"CUPPED"', 2)))
    assert [(loc.uri.rsplit("/", 1)[-1], loc.range.start.line + 1, loc.range.start.character + 1)
            for loc in found] == [("palm.body", 16, 7)]


async def test_completion_inside_a_string_and_in_weight(tmp_path):
    (tmp_path / "palm.body").write_bytes(PALM.read_bytes())
    for text, needle, offset in ((PROGRAM + 'X = WEIGHT("PALM", "', 'WEIGHT("PALM", "', 16),
                                 (PROGRAM + '1, 2 SHAPE PALM, "C', '"C', 2),
                                 (PROGRAM + "X = WEIGHT(PALM, ", "WEIGHT(PALM, ", 13)):
        a = analyse(text, str(tmp_path / "c.mop"))
        labels = {c.label for c in a.completion(*place(text, needle, offset, nth=text.count(needle) - 1))}
        assert labels == {"CUPPED", "SPREAD"}, text


async def test_the_body_outline_lists_each_objects_shapes_and_folds_them():
    from mop.lsp.bodies import analyse_body

    a = analyse_body(PALM.read_text(), str(PALM))
    assert a.errors == []
    outline = {s.name: [c.name for c in s.children] for s in a.symbols()}
    assert outline == {"PALM": ["AXIS 1", "SHAPE CUPPED", "SHAPE SPREAD"], "FINGER": ["AXIS 1", "SHAPE CURLED"]}
    folds = {(f.first, f.last) for f in a.folding_ranges()}
    assert (18, 20) in folds  # SHAPE SPREAD and its two points
