"""Shared wording of the file readers' errors: did-you-mean suggestions, type names."""

from __future__ import annotations

import difflib
from collections.abc import Sequence
from typing import Any

from creepgroan.errors import ParameterError


def did_you_mean(word: str, choices: Sequence[str]) -> str:
    """``'; did you mean "x"?'`` for the closest of ``choices``, or ``""``."""
    match = difflib.get_close_matches(word, list(choices), n=1)
    return f'; did you mean "{match[0]}"?' if match else ""


def unknown(where: str, word: str, kind: str, choices: Sequence[str]) -> ParameterError:
    """The error for an unknown ``kind`` (key, section, ...): a suggestion and the allowed ones."""
    return ParameterError(
        where, f"unknown {kind}{did_you_mean(word, choices)} (allowed: {', '.join(choices)})"
    )


def type_name(value: Any) -> str:
    """How a TOML value is named in an error message."""
    return {dict: "a table", list: "an array", str: "a string", bool: "a boolean"}.get(
        type(value), repr(value)
    )
