"""Seeded mutations of a JSON-like document, for the tests that check bad input is refused, never a crash.

    for what, doc in mutations(document, rng, n=500): ...   # a deep copy with one change at a random path

A change is one of: a value of another type or out of range in place of a value, a key deleted, an unknown
key added. The values are those the fuzzing passes of session 30 found crashing a reader.
"""

from __future__ import annotations

import copy
import json
import random
from collections.abc import Iterator
from typing import Any

ODD_VALUES: tuple[Any, ...] = (
    None, True, False, 0, -1, 1, 2**40, 10**30, -(10**30), 1e308, -1e308, 1e13, 1e-300, -0.5, "", "x", "a" * 2000,
    "cf1/../x", "\u0661\u0662", [], {}, [1, 2], [[1, 2, 3]], {"a": 1},
    json.loads("[" * 40 + "]" * 40),  # deeper than a payload's or a mission's nesting may go
)


def paths(doc: Any, prefix: tuple = ()) -> list[tuple]:
    """Every path (tuple of keys and indices) to a value inside doc, the root excluded."""
    found = []
    items = doc.items() if isinstance(doc, dict) else enumerate(doc) if isinstance(doc, list) else ()
    for key, value in items:
        found.append(prefix + (key,))
        found.extend(paths(value, prefix + (key,)))
    return found


def mutations(doc: Any, rng: random.Random, n: int) -> Iterator[tuple[str, Any]]:
    """n (description, mutated copy) pairs of doc."""
    where = paths(doc)
    for _ in range(n):
        path = rng.choice(where)
        mutated = copy.deepcopy(doc)
        parent = mutated
        for key in path[:-1]:
            parent = parent[key]
        last = path[-1]
        action = rng.random()
        if action < 0.1 and isinstance(parent, dict):
            del parent[last]
            yield f"delete {path}", mutated
        elif action < 0.2 and isinstance(parent, dict):
            parent["unexpected_key"] = 1
            yield f"add a key beside {path}", mutated
        else:
            value = rng.choice(ODD_VALUES)
            parent[last] = copy.deepcopy(value)
            yield f"{path} = {str(value)[:40]}", mutated
