"""YAML text -> plain data, with where each field is written and duplicate keys refused.

PyYAML's safe loader builds the data (no arbitrary objects); the node tree it
composes on the way gives each field path the line and column it is written
at, so a schema error can point into the file. A repeated key, which YAML
loaders silently resolve to the last value (two robots named cf3 would become
one), is an error here.
"""

from __future__ import annotations

from typing import Any

import yaml

from groundstation.mission.declarative import Path, format_path

Marks = dict[Path, tuple[int, int]]  # field path -> (line, column), 1-based


class YamlProblem(Exception):
    """Unreadable YAML: `message`, with `line`/`column` (1-based) when known and `where` (a field path) if any."""

    def __init__(self, message: str, line: int | None = None, column: int | None = None, where: str | None = None) -> None:
        self.message, self.line, self.column, self.where = message, line, column, where
        super().__init__(message)


def parse(text: str) -> tuple[Any, Marks]:
    """(data, marks) of one YAML document; YamlProblem on a syntax error, several documents or a repeated key."""
    loader = yaml.SafeLoader(text)
    try:
        node = loader.get_single_node()
        marks: Marks = {}
        if node is not None:
            _index(node, (), marks)
        data = loader.construct_document(node) if node is not None else None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        problem = exc.problem or exc.context or "unreadable"
        context = f" ({exc.context})" if exc.context and exc.problem else ""
        raise YamlProblem(f"YAML syntax error: {problem}{context}",
                          None if mark is None else mark.line + 1, None if mark is None else mark.column + 1) from None
    except yaml.YAMLError as exc:
        raise YamlProblem(f"YAML syntax error: {exc}") from None
    finally:
        loader.dispose()
    return data, marks


def _index(node: yaml.Node, path: Path, marks: Marks) -> None:
    if len(path) > 64:
        return  # a self-referencing alias; the schema refuses what it builds
    if isinstance(node, yaml.MappingNode):
        first: dict[str, yaml.Node] = {}
        for key_node, value_node in node.value:
            if not isinstance(key_node, yaml.ScalarNode):
                continue  # a complex key: the schema refuses it with its parent's path
            key = key_node.value
            if key == "<<":
                continue  # merge keys: their fields are found under the mapping that merges them
            if key in first:
                raise YamlProblem(f"duplicate key {key!r} (first written at line {first[key].start_mark.line + 1})",
                                  key_node.start_mark.line + 1, key_node.start_mark.column + 1,
                                  where=format_path(path + (key,)))
            first[key] = key_node
            marks[path + (key,)] = (key_node.start_mark.line + 1, key_node.start_mark.column + 1)
            _index(value_node, path + (key,), marks)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            marks[path + (i,)] = (item.start_mark.line + 1, item.start_mark.column + 1)
            _index(item, path + (i,), marks)


def locate(marks: Marks, path: Path) -> tuple[int, int] | None:
    """Line and column of `path`, or of its longest prefix that is written in the file."""
    for n in range(len(path), 0, -1):
        if path[:n] in marks:
            return marks[path[:n]]
    return None
