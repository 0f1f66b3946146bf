"""Telling what a syntax error means from the parser state it happens in, by
example — lark's `UnexpectedInput.match_examples`, done here instead.

We do not call lark's own: in lark 1.3.1, with `use_accepts=True`, it formats
a debug message with `%d` and a parser state whenever two examples share a
state but not their accepted tokens, and so raises `TypeError` from inside
error reporting (the nine bytes `AXIS 1 1F` in a body file were enough). It
also parses every example again for every error; here each example is parsed
once and its error kept, so a file with many bad lines costs little more
than one with a few.

The matching rule is lark's: an example whose error has the same parser
state (and, with `use_accepts`, accepts the same tokens) matches; an exact
token wins, then one of the same type (with `token_type_match_fallback`),
then the first of the same state."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Generic, TypeVar

from lark.exceptions import UnexpectedEOF, UnexpectedInput, UnexpectedToken

T = TypeVar("T")


class Examples(Generic[T]):
    """Malformed examples by label, parsed once on first use."""

    def __init__(self, parse: Callable[[str], object], examples: Mapping[T, list[str]], *,
                 use_accepts: bool = True, token_type_match_fallback: bool = False):
        self._parse = parse
        self._examples = examples
        self._use_accepts = use_accepts
        self._fallback = token_type_match_fallback
        self._errors: list[tuple[T, UnexpectedInput]] | None = None

    def _parsed(self) -> list[tuple[T, UnexpectedInput]]:
        if self._errors is None:
            errors: list[tuple[T, UnexpectedInput]] = []
            for label, texts in self._examples.items():
                for text in texts:
                    try:
                        self._parse(text)
                    except UnexpectedInput as e:
                        errors.append((label, e))
            self._errors = errors
        return self._errors

    def match(self, error: UnexpectedInput) -> T | None:
        """The label of the example that best matches `error`, or None. Never
        raises: a failure inside the parser library means "no example"."""
        try:
            return self._match(error)
        except Exception:
            return None

    def _match(self, error: UnexpectedInput) -> T | None:
        if getattr(error, "state", None) is None:
            return None
        with_token = (UnexpectedToken, UnexpectedEOF)
        candidate: T | None = None
        by_type = False
        for label, example in self._parsed():
            if example.state != error.state:
                continue
            if (self._use_accepts and isinstance(error, UnexpectedToken) and isinstance(example, UnexpectedToken)
                    and example.accepts != error.accepts):
                continue
            if isinstance(error, with_token) and isinstance(example, with_token):
                if example.token == error.token:
                    return label
                if self._fallback and example.token.type == error.token.type and not by_type:
                    candidate, by_type = label, True
            if candidate is None:
                candidate = label
        return candidate
