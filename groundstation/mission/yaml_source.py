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


MAX_DEPTH = 32  # a mission is a few levels deep; PyYAML and the checks recurse, and 1000 levels exhaust Python's stack
# what PyYAML's constructors raise on a scalar they cannot read: int() of more than 4300 digits, an explicit tag
# on text not of its kind (!!bool abc, !!timestamp '', !!int '-')
CONSTRUCTOR_FAILURES = (ValueError, KeyError, AttributeError, IndexError, TypeError, OverflowError)
MAX_VALUES = 200_000  # values the document expands to (aliases counted at each use): a few thousand in a big mission
MAX_INTEGER = 2**53  # beyond it an integer cannot be a float exactly, and torch's seed and float() overflow
MAX_NUMBER = 1e9  # no mission quantity (m, s, Hz, ports, gains) comes near it; 1e200 overflowed the checks' squares


def parse(text: str) -> tuple[Any, Marks]:
    """(data, marks) of one YAML document; YamlProblem on a syntax error, several documents, a repeated key, or a
    document that could not be a mission: nested too deep, referring to itself, expanding to too many values, a
    number beyond MAX_INTEGER / MAX_NUMBER (each named by its path)."""
    loader = None
    try:
        loader = yaml.SafeLoader(text)  # a control character is refused here already (ReaderError)
        node = loader.get_single_node()
        marks: Marks = {}
        if node is not None:
            _index(node, (), marks, set())
        data = loader.construct_document(node) if node is not None else None
    except RecursionError:
        raise YamlProblem(f"YAML nested too deeply (a mission is at most {MAX_DEPTH} levels deep)") from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        problem = exc.problem or exc.context or "unreadable"
        context = f" ({exc.context})" if exc.context and exc.problem else ""
        raise YamlProblem(f"YAML syntax error: {problem}{context}",
                          None if mark is None else mark.line + 1, None if mark is None else mark.column + 1) from None
    except yaml.YAMLError as exc:
        raise YamlProblem(f"YAML syntax error: {exc}") from None
    except CONSTRUCTOR_FAILURES:
        raise _unreadable(node) from None  # type: ignore[arg-type]  # set before construction began
    finally:
        if loader is not None:
            loader.dispose()
    _check_values(data, marks)
    return data, marks


def _unreadable(root: yaml.Node) -> YamlProblem:
    """The first scalar (in document order) PyYAML's constructors cannot read, with its line and column (each tried
    on a loader of its own: the one that failed holds the node it was building)."""
    stack, seen = [root], set()
    while stack:
        node = stack.pop()
        if id(node) in seen:
            continue
        seen.add(id(node))
        if isinstance(node, yaml.ScalarNode):
            fresh = yaml.SafeLoader("")
            try:
                fresh.construct_object(node)
            except yaml.YAMLError:
                continue  # refused as the syntax error it is, once the one that broke construction is named
            except CONSTRUCTOR_FAILURES as exc:
                tag = "!!" + node.tag.rsplit(":", 1)[-1]
                why = f" ({exc})" if isinstance(exc, ValueError) else ""
                return YamlProblem(f"YAML value not readable as {tag}: {node.value[:40]!r}{why}",
                                   node.start_mark.line + 1, node.start_mark.column + 1)
            finally:
                fresh.dispose()
        elif isinstance(node, yaml.MappingNode):
            stack.extend(n for pair in reversed(node.value) for n in reversed(pair))
        elif isinstance(node, yaml.SequenceNode):
            stack.extend(reversed(node.value))
    return YamlProblem("YAML value not readable")


def _check_values(data: Any, marks: Marks) -> None:
    """YamlProblem naming the path (and line) of the first value no mission can hold (see parse)."""
    stack: list[tuple[Any, Path, frozenset[int]]] = [(data, (), frozenset())]
    seen = 0
    while stack:
        value, path, ancestors = stack.pop()
        seen += 1
        if seen > MAX_VALUES:
            raise YamlProblem(f"the document expands to more than {MAX_VALUES} values (YAML aliases used many times?)")
        if isinstance(value, bool):
            continue
        if isinstance(value, int) and abs(value) > MAX_INTEGER:
            digits = len(str(abs(value)))
            raise _problem(f"expected a number within +-{MAX_INTEGER}, found an integer of {digits} digits", path,
                           marks)
        if isinstance(value, float) and abs(value) > MAX_NUMBER and abs(value) != float("inf"):
            raise _problem(f"expected a number within +-{MAX_NUMBER:g}, found {value:g}", path, marks)
        if isinstance(value, (dict, list)):
            if id(value) in ancestors:
                raise _problem("a YAML alias refers to a value that contains it", path, marks)
            if len(path) >= MAX_DEPTH:
                raise _problem(f"nested deeper than {MAX_DEPTH} levels", path, marks)
            inner = ancestors | {id(value)}
            items = value.items() if isinstance(value, dict) else enumerate(value)
            stack.extend((v, path + (k,), inner) for k, v in items)


def _problem(message: str, path: Path, marks: Marks) -> YamlProblem:
    line, column = locate(marks, path) or (None, None)
    return YamlProblem(message, line, column, where=format_path(path) or None)


def _index(node: yaml.Node, path: Path, marks: Marks, indexed: set[int]) -> None:
    """marks of every field, each node once: an alias's fields are located at its anchor (an alias of an alias,
    doubling at each level, made this exponential)."""
    if id(node) in indexed or len(path) > MAX_DEPTH:
        return  # nested too deep or referring to itself: _check_values refuses what it builds
    indexed.add(id(node))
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
            _index(value_node, path + (key,), marks, indexed)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            marks[path + (i,)] = (item.start_mark.line + 1, item.start_mark.column + 1)
            _index(item, path + (i,), marks, indexed)


def locate(marks: Marks, path: Path) -> tuple[int, int] | None:
    """Line and column of `path`, or of its longest prefix that is written in the file."""
    for n in range(len(path), 0, -1):
        if path[:n] in marks:
            return marks[path[:n]]
    return None
