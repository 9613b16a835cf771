"""Errors that reach a person: each carries a message that names what is wrong."""

from __future__ import annotations

import difflib
from collections.abc import Iterable


class InputError(Exception):
    """Bad input from a person or a file (mission, CLI argument, pattern description).

    The CLI prints the message and exits with code 2, never a traceback.
    """

    def __init__(self, message: str, *, where: str | None = None) -> None:
        self.where = where
        super().__init__(f"{where}: {message}" if where else message)


def did_you_mean(word: str, choices: Iterable[str]) -> str:
    """" (did you mean 'x'?)" for the choice closest to `word` (its case aside), else "": for a misspelt key or name."""
    options = list(choices)
    close = difflib.get_close_matches(word, options, n=1) or difflib.get_close_matches(word.lower(), options, n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""
