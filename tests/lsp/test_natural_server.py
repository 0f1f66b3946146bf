"""The language server on a program in words (docs/mop.md, "Statements in
words"), over stdio as the editor starts it: no diagnostics for a good one,
diagnostics at the word for a mistake, hovers on the words and on bare
names, completion of bare object names and adverbs, and semantic tokens that
colour the words as keywords and bare names as names."""

from __future__ import annotations

import pytest
from lsprotocol import types

from mop.lsp.tokens import TOKEN_TYPES

from .test_server import complete, doc, folder, hover_text, open_doc

pytestmark = pytest.mark.asyncio(loop_scope="module")

WORDS = '''\
LOAD "finger.body"
DEFINE B AS TABLE 0, .2, .6, 1, .6, .2, 0
IN FRAMES 76 TO 175 WITH B ROTATE PALM 1 BY 30
DEFINE ROTFIN OF A, C AS BEGIN
  ROTATE F1 1 BY A
  IN FRAMES FIRST TO FIRST + 5 SMOOTHLY ROTATE F2 1 BY C
END
IN FRAMES 10 TO 60 ROTFIN 45, 50
IN FRAMES 1 TO 20 SLOWLY MOVE F3 TO CLOSED
'''


async def test_a_program_in_words_has_no_diagnostics_and_its_mistakes_are_placed(client):
    _, found = await open_doc(client, folder(client) / "words.mop", WORDS)
    assert found == []
    broken = WORDS.replace("PALM 1 BY 30", "PALM 1 BI 30")
    _, found = await open_doc(client, folder(client) / "broken.mop", broken)
    assert len(found) == 1
    d = found[0]
    col = broken.split("\n")[2].index("BI")
    assert (d.range.start.line, d.range.start.character, d.range.end.character) == (2, col, col + 2)
    assert "expected the word BY here, not 'BI'; did you mean 'BY'?" in d.message


async def test_hovers_on_words_and_bare_names(client):
    uri, _ = await open_doc(client, folder(client) / "hover.mop", WORDS)
    move = await hover_text(client, uri, WORDS, "MOVE F3")
    assert "POSITION" in move and "In words: `MOVE object TO position` or `MOVE object axis TO position`" in move
    rotate = await hover_text(client, uri, WORDS, "ROTATE PALM")
    assert "frames 76" in rotate and "`ROTATE object axis BY degrees`" in rotate
    slowly = await hover_text(client, uri, WORDS, "SLOWLY")  # the rate it says
    assert "**SLOWIN** — built-in rate" in slowly and "starts slowly" in slowly
    assert "frame period" in await hover_text(client, uri, WORDS, "FRAMES", nth=0)
    palm = await hover_text(client, uri, WORDS, "PALM 1")
    assert "PALM" in palm and "axis" in palm
    assert "ROTFIN" in await hover_text(client, uri, WORDS, "ROTFIN 45")


async def test_completion_offers_bare_objects_and_adverbs(client):
    text = WORDS + "IN FRAMES 1 TO 5 \nROTATE \n"
    uri, _ = await open_doc(client, folder(client) / "complete.mop", text)
    after_period = await complete(client, uri, text, "IN FRAMES 1 TO 5 \n", 17)
    assert {"SMOOTHLY", "SLOWLY", "ROTATE", "ROTFIN"} <= set(after_period)
    operand = await complete(client, uri, text, "ROTATE \n", 7)
    assert {"PALM", "F1", "F2", "F3"} <= set(operand)
    assert operand["PALM"].kind == types.CompletionItemKind.Variable or operand["PALM"].detail.startswith("object")


async def test_semantic_tokens_colour_the_words(client):
    uri, _ = await open_doc(client, folder(client) / "tokens.mop", WORDS)
    result = await client.text_document_semantic_tokens_full_async(types.SemanticTokensParams(text_document=doc(uri)))
    data, lines = result.data, WORDS.split("\n")
    line = col = 0
    decoded = []
    for i in range(0, len(data), 5):
        dl, dc, length, kind, _ = data[i:i + 5]
        line += dl
        col = col + dc if dl == 0 else dc
        decoded.append((line, lines[line][col:col + length], TOKEN_TYPES[kind]))
    got = {(n, w): k for n, w, k in decoded}
    for word in ("IN", "FRAMES", "TO", "WITH", "BY", "ROTATE"):
        assert got[(2, word)] == "keyword", word
    assert got[(2, "PALM")] == "string" and got[(2, "B")] == "enumMember"
    assert got[(1, "DEFINE")] == "keyword" and got[(1, "AS")] == "keyword"
    assert got[(3, "ROTFIN")] == "function" and got[(3, "A")] == "parameter"
    assert got[(8, "SLOWLY")] == "enumMember" and got[(8, "MOVE")] == "keyword"
