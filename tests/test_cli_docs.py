"""Every `gs ...` command line that README.md and docs/*.md quote still parses against the real CLI.

Parse only: nothing runs, nothing opens a bus. Each line is walked from the root `gs` group through its subcommands
with click's own parsing (`make_context` on a copy of each command), so that an unknown subcommand or option, a
missing option value, an extra argument, or a value of the wrong type or out of its range (or choices) fails, and
the failure names the doc file and line, the command as written and the first thing the CLI refused in it.

Where commands are found:
- Code lines: fenced blocks with no info string or a shell one (bash, sh, shell, console, zsh), except pictures (a
  block drawn with arrows such as `-->`, `─`, `▶`). There every segment (split at `&&`, `||`, `;` and a spaced
  ` | `; the inside of `$(...)` is a segment of its own) whose command word is `gs` or `.venv/bin/gs`, after
  VAR=value prefixes and wrappers (`nice -n 10`, `time`, ...), is checked. A `# comment` is dropped, a `\\` at the
  end of a line joins the next one, and an indented line that starts with `[` or `-` right after a line continues
  it (that is how the synopses wrap). Redirections (`> out.txt`, `2>&1`) and a `$ ` prompt are dropped.
- Mentions: inline code spans outside fences (also those that wrap onto the next line of a paragraph) that start
  with `gs ` or `.venv/bin/gs `.

How the notation reads:
- Synopses: brackets are dropped, so that every bracketed option is parsed as present; a lone `...` is dropped
  and `X...` reads as X; `a|b` (no spaces) and `--a/--b` are alternatives and every combination is parsed; a
  subcommand written `list/show/gallery` stands for each of them.
- Placeholders: a value with a word in CAPITALS (MISSION, N, DIR0/cvar.json, COPY.yaml, cuda:N, tcp/HOST:PORT),
  an `<angle>` name or a `$VAR` stands for a value the reader supplies. It fills its slot, so option arity, extra
  arguments and required arguments are still checked, but it is not converted (type, range, choices, existence).
  A one-letter library name such as the pattern `A` reads as a placeholder too; it only skips a string's check.
  A placeholder subcommand (`gs bench NAME --help`) passes when the rest parses for some subcommand of its group.
- Code lines are whole commands: their required arguments and subcommand must be there. Prose names commands
  and options in passing (`gs kill`, `gs bench`, `gs worker --connect`), so a mention need not give required
  parameters, and an option that ends a mention may go without its value.

What is not run: parameter callbacks, since they probe the machine (a writable --out folder is made and removed
again, --device cuda asks torch for a GPU), and with them --help's eager callback (it prints and exits). Checks
the command bodies make after parsing (`--scenarios` names, drone names) are not made either. No parameter
declares exists=True today; one that did would look for a concrete path relative to the repository root (the
check runs there), so an output of an earlier command is best written as a placeholder.
"""

from __future__ import annotations

import copy
import difflib
import functools
import itertools
import re
import shlex
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
import typer

from groundstation.cli.main import app

try:  # typer >= 0.2x vendors click as typer._click and exports no base class of its usage errors
    from typer._click.exceptions import ClickException
except ImportError:  # pragma: no cover - older typer on top of click
    from click.exceptions import ClickException

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]

SHELL_FENCES = {"", "bash", "sh", "shell", "console", "zsh", "shell-session"}
PICTURE_MARKS = ("-->", "─", "│", "▶", "◀", "▲", "▼")
WRAPPERS = {"nice", "time", "env", "timeout", "nohup", "sudo", "taskset", "exec", "command"}
SEPARATORS = {"&&", "||", "|", ";", "&"}
# a word in capitals not glued to lower-case letters (MISSION, DIR0, k1024_FIELD, cuda:N), <name>, $VAR
PLACEHOLDER = re.compile(r"(?<![A-Za-z0-9])[A-Z][A-Z0-9_]*(?![a-z])|<[^<>\s]+>|\$")
REDIRECT = re.compile(r"\d*(>>?|<)(&\d+)?")
REDIRECT_GLUED = re.compile(r"\d*(>>?|<)\S+")
FENCE = re.compile(r"^\s*(`{3,}|~{3,})\s*([^`\s]*)")  # indented too: a fence inside a list item
ASSIGNMENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*=")
SUBSTITUTION = re.compile(r"\$\(([^()]*)\)")


@dataclass(frozen=True)
class DocCommand:
    """One `gs` command as a doc writes it: `words` are the shell words after `gs` (None: they did not split)."""

    path: Path
    line: int
    text: str
    words: tuple[str, ...] | None
    complete: bool  # a code line (True) or a mention in prose (False)

    def where(self) -> str:
        try:
            shown = self.path.relative_to(ROOT)
        except ValueError:
            shown = self.path
        return f"{shown}:{self.line}"


def _shell_prepare(text: str, space_operators: bool = True) -> str:
    """The line up to a shell comment (a `#` that starts a word outside quotes, not the `#` of a URL), with the
    operators `;`, `&&` and `||` outside quotes set apart as words of their own."""
    quote = ""
    out = []
    i = 0
    while i < len(text):
        char = text[i]
        if quote:
            quote = "" if char == quote else quote
        elif char in "'\"":
            quote = char
        elif char == "#" and (i == 0 or text[i - 1].isspace()):
            break
        elif space_operators and (char == ";" or text.startswith(("&&", "||"), i)):
            operator = text[i:i + 1] if char == ";" else text[i:i + 2]
            out.append(f" {operator} ")
            i += len(operator)
            continue
        out.append(char)
        i += 1
    return "".join(out)


def _gs_segments(text: str) -> list[tuple[str, ...] | None]:
    """The argument words of each `gs` command in a shell line (None for a line shlex cannot split)."""
    inner = [m[1] for m in SUBSTITUTION.finditer(text)]
    text = SUBSTITUTION.sub("$SUBST", text)
    try:
        words = shlex.split(_shell_prepare(text), comments=False)
    except ValueError:
        return [None] if re.search(r"(^|\s)(\S*/)?gs\s", text) else []
    segments: list[list[str]] = [[]]
    skip_next = False
    for word in words:
        if skip_next:
            skip_next = False
        elif word in SEPARATORS:
            segments.append([])
        elif REDIRECT.fullmatch(word):
            skip_next = "&" not in word  # `> file` takes the next word, `2>&1` does not
        elif REDIRECT_GLUED.fullmatch(word) and not re.fullmatch(r"<[^<>\s]+>", word):
            pass  # `>out.txt`, `2>/dev/null`; a lone `<hub>` is a placeholder
        else:
            segments[-1].append(word)
    found: list[tuple[str, ...] | None] = []
    for segment in segments:
        while segment and ASSIGNMENT.match(segment[0]):
            segment = segment[1:]
        if segment and segment[0] in WRAPPERS:
            segment = list(itertools.dropwhile(lambda w: not _is_gs(w), segment))
        if segment and _is_gs(segment[0]):
            found.append(tuple(segment[1:]))
    for command in inner:
        found.extend(_gs_segments(command))
    return found


def _is_gs(word: str) -> bool:
    return word == "gs" or word.endswith("/gs")


def _fenced_lines(lines: list[str]) -> tuple[list[tuple[int, str]], set[int]]:
    """(line number, logical line) of the shell fences, and the numbers of every line inside or on a fence."""
    commands: list[tuple[int, str]] = []
    fenced: set[int] = set()
    i = 0
    while i < len(lines):
        opening = FENCE.match(lines[i])
        if not opening:
            i += 1
            continue
        marker, info = opening[1], opening[2].lower()
        end = i + 1
        while end < len(lines) and not re.fullmatch(rf"\s*{marker[0]}{{{len(marker)},}}\s*", lines[end]):
            end += 1
        fenced.update(range(i + 1, end + 2))  # 1-based: the opening fence to the closing one
        body = list(enumerate(lines[i + 1:end], start=i + 2))
        picture = any(mark in text for _, text in body for mark in PICTURE_MARKS)
        if info in SHELL_FENCES and not picture:
            commands.extend(_logical_lines(body))
        i = end + 1
    return commands, fenced


def _logical_lines(body: list[tuple[int, str]]) -> list[tuple[int, str]]:
    """Join `\\` continuations, and the lines indented deeper that start with `[` or `-` (how a synopsis wraps),
    onto the line they continue."""
    joined: list[tuple[int, str]] = []
    open_continuation = False
    line_indent = 0
    for number, text in body:
        text = re.sub(r"^(\s*)\$\s+", r"\1", text)  # a `$ ` prompt
        indent = len(text) - len(text.lstrip())
        wraps = joined and indent > line_indent and text.lstrip()[:1] in ("[", "-")
        if joined and (open_continuation or wraps):
            start, before = joined[-1]
            joined[-1] = (start, before + " " + text.strip())
        else:
            joined.append((number, text))
            line_indent = indent
        open_continuation = joined[-1][1].rstrip().endswith("\\")
        if open_continuation:
            start, before = joined[-1]
            joined[-1] = (start, before.rstrip()[:-1])
    return joined


def _code_spans(lines: list[str], fenced: set[int]) -> list[tuple[int, str]]:
    """(line number, text) of the inline code spans outside fences; a span does not cross a blank line."""
    text = "\n".join("" if number in fenced else line for number, line in enumerate(lines, start=1))
    spans: list[tuple[int, str]] = []
    pos = 0
    while (opening := re.compile(r"(?<!`)`+(?!`)").search(text, pos)) is not None:
        ticks = opening[0]
        closing = re.compile(rf"(?<!`){ticks}(?!`)").search(text, opening.end())
        if closing is None or re.search(r"\n[ \t]*\n", text[opening.end():closing.start()]):
            pos = opening.end()  # an unmatched backtick is a literal one
            continue
        content = text[opening.end():closing.start()].replace("\n", " ").replace("\\|", "|")
        spans.append((text.count("\n", 0, opening.start()) + 1, content.strip()))
        pos = closing.end()
    return spans


def extract_commands(paths: list[Path]) -> list[DocCommand]:
    """Every `gs` command line in these Markdown files: code lines, then prose mentions, each in file order."""
    found: list[DocCommand] = []
    for path in paths:
        lines = path.read_text(encoding="utf-8").splitlines()
        code, fenced = _fenced_lines(lines)
        for number, text in code:
            shown = _shell_prepare(text, space_operators=False).strip()  # the failure need not repeat the comment
            found.extend(DocCommand(path, number, shown, words, True) for words in _gs_segments(text))
        for number, text in _code_spans(lines, fenced):
            if text.startswith(("gs ", ".venv/bin/gs ")):
                found.extend(DocCommand(path, number, text, words, False) for words in _gs_segments(text))
    return found


def _variants(words: tuple[str, ...]) -> list[list[str]]:
    """The command lines a synopsis stands for: brackets and ellipses dropped, each combination of alternatives."""
    choices: list[list[str]] = []
    for word in words:
        word = word.replace("[", "").replace("]", "")
        if word.endswith("..."):
            word = word[:-3]
        if not word:
            continue
        if "|" in word.strip("|"):
            choices.append([w for w in word.split("|") if w])
        elif re.fullmatch(r"--[\w-]+(/--[\w-]+)+", word):
            choices.append(word.split("/"))
        else:
            choices.append([word])
    return [list(variant) for variant in itertools.product(*choices)]


def _words_of(value: Any) -> list[str]:
    """The command-line words a parsed value came from (a flag's bool came from none)."""
    if isinstance(value, str):
        return [value]
    if isinstance(value, (list, tuple)):
        return [w for v in value for w in _words_of(v)]
    return []


def _holds_placeholder(value: Any) -> bool:
    return any(PLACEHOLDER.search(word) for word in _words_of(value))


def _quiet_param(param: Any, complete: bool) -> Any:
    """A copy of a parameter that converts what the line gives, but calls no callback and takes placeholders as
    they are (a mention needs no required value)."""
    if hasattr(param, "get_runtime_param"):
        param.get_runtime_param()  # typer builds its converter lazily: once here, shared by the copies
    quiet = copy.copy(param)
    quiet.callback = None
    if not complete:
        quiet.required = False
    convert = quiet.process_value

    def process_value(ctx: Any, value: Any) -> Any:
        given = ctx.get_parameter_source(quiet.name)
        if given is None or given.name != "COMMANDLINE":
            return convert(ctx, value)
        # click hands an option the next word whatever it is: `--connect --record` would hide --record
        swallowed = [w for w in _words_of(value) if w.startswith("--")] if quiet.param_type_name == "option" else []
        if swallowed:
            raise typer.BadParameter(f"takes a value, and the next word is the option {swallowed[0]}", ctx, quiet)
        return value if _holds_placeholder(value) else convert(ctx, value)

    quiet.process_value = process_value
    return quiet


@functools.cache
def _quiet_command(command: Any, complete: bool) -> Any:
    probe = copy.copy(command)
    probe.params = [_quiet_param(p, complete) for p in command.get_params(typer.Context(command))]
    probe.add_help_option = False  # its quiet copy is in params now
    probe.no_args_is_help = False
    return probe


def _parse(command: Any, path: str, args: list[str], parent: Any, complete: bool) -> str | None:
    """None when `args` parse for `command` (named `path`) and its subcommands, otherwise what is wrong."""
    try:
        ctx = _quiet_command(command, complete).make_context(path.split()[-1], list(args), parent=parent)
    except ClickException as exc:
        return f"{path}: {exc.format_message()}"
    if not hasattr(command, "commands"):
        return None
    # a group's context keeps the subcommand's name apart from its arguments (click 8.2 made it private)
    named = getattr(ctx, "_protected_args", None)
    named = list(getattr(ctx, "protected_args", []) if named is None else named)
    if not named:
        if complete and not getattr(command, "invoke_without_command", False):
            return f"{path}: a subcommand is missing ({', '.join(command.list_commands(ctx))})"
        return None
    name, rest = named[0], [*named[1:], *ctx.args]
    known = list(command.list_commands(ctx))
    if PLACEHOLDER.fullmatch(name):
        problems = [_parse(command.get_command(ctx, n), f"{path} {n}", rest, ctx, complete) for n in known]
        if all(problems):
            return f"{path} {name}: no subcommand accepts {' '.join(rest)!r} (e.g. {problems[0]})"
        return None
    for part in name.split("/") if "/" in name and name not in known else [name]:
        sub = command.get_command(ctx, part)
        if sub is None:
            near = difflib.get_close_matches(part, known, n=1)
            hint = f"; did you mean {near[0]!r}?" if near else ""
            return f"{path}: no such command {part!r} (commands: {', '.join(known)}){hint}"
        problem = _parse(sub, f"{path} {part}", rest, ctx, complete)
        if problem:
            return problem
    return None


@functools.cache
def _root() -> Any:
    # building the click tree from the typer app costs tens of milliseconds: once for all lines
    return typer.main.get_command(app)


def check_command(command: DocCommand) -> str | None:
    """None when every command line the doc's text stands for parses, otherwise what is wrong with the first that
    does not."""
    if command.words is None:
        return "the line does not split into shell words (an unclosed quote?)"
    root = _root()
    for args in _variants(command.words):
        problem = _parse(root, "gs", args, None, command.complete)
        if problem and not command.complete and args and args[-1].startswith("-"):
            # prose names an option without its value: try it with one
            if _parse(root, "gs", [*args, "VALUE"], None, False) is None:
                problem = None
        if problem:
            shown = "" if len(_variants(command.words)) == 1 else f" (read as: gs {' '.join(args)})"
            return problem + shown
    return None


def problems_in(paths: list[Path]) -> list[str]:
    """`file:line: `command`: what is wrong` for every command line in these files that does not parse."""
    found = []
    for command in extract_commands(paths):
        problem = check_command(command)
        if problem:
            kind = "code" if command.complete else "mention"
            found.append(f"{command.where()}: {kind} `{command.text}`: {problem}")
    return found


@pytest.fixture(autouse=True)
def _at_the_repository_root(monkeypatch: pytest.MonkeyPatch) -> None:
    # a concrete relative path in the docs (mission_files/aero.yaml) means one under the repository root
    monkeypatch.chdir(ROOT)


@pytest.mark.parametrize("doc", DOCS, ids=[str(p.relative_to(ROOT)) for p in DOCS])
def test_every_quoted_gs_command_parses(doc: Path) -> None:
    problems = problems_in([doc])
    assert not problems, "gs command lines in the docs that the CLI no longer parses:\n" + "\n".join(problems)


def test_the_docs_quote_commands_in_code_and_in_prose() -> None:
    commands = extract_commands(DOCS)
    # an extraction that finds nothing would pass every check above
    assert sum(c.complete for c in commands) >= 50, "few code lines found: has the fence parsing broken?"
    assert sum(not c.complete for c in commands) >= 50, "few mentions found: has the code span parsing broken?"


GOOD = """\
Prose: `gs validate MISSION...`, `gs kill AGENT [--crash]`, `gs bench NAME --help`, `gs worker --connect`,
`gs patterns list/show/gallery`, `gs launch mission_files/aero.yaml
--headless --spawn fork|exec`, `gs/cmd/kill` (a key), `gs` and `make demo`.

```bash
gs status --timeout 2   # it's a comment: --bogus
FOO=1 nice -n 10 gs launch mission_files/demo.yaml --summary /tmp/x/s.json && gs land cf3 | tee out.txt
gs radio MISSION --seed N \\
    --fallback-lead 0.75 0.1667 > log.txt 2>&1
gs sim MISSION [--lockstep/--realtime]
       [--max-ticks 5]
echo "$(gs kill cf1 --crash)"; gs advance
gs dashboard --mission M --connect <hub> [--record PATH]
```

```
mission YAML --> gs sequencer --(mission/pattern)--> workers
gs sim: a picture, not a command
```

```python
# gs sim: a comment in Python
```

- In a list item:

  ```console
  $ gs validate mission_files/demo.yaml
  ```
"""

BAD = """\
`gs launch --bogus-option`, `gs bench nosuch --trials 1`, `gs status
--timeout soon`.

```
gs advance cf3
gs worker --phase 1.5
gs sim MISSION [--max-ticks N] [--no-such-flag]
echo "$(gs status --jsn)"
gs land;gs kil
gs dashboard --connect --record run.rrd
gs sim
gs bench
gs launch MISSION --device cpu|cuda --spawn fork|exec --lockstep/--bogus
```
"""


def test_the_notation_reads_as_the_cli_means_it(tmp_path: Path) -> None:
    doc = tmp_path / "good.md"
    doc.write_text(GOOD, encoding="utf-8")
    commands = extract_commands([doc])
    assert [(c.line, c.words) for c in commands if c.complete] == [
        (6, ("status", "--timeout", "2")),
        (7, ("launch", "mission_files/demo.yaml", "--summary", "/tmp/x/s.json")),
        (7, ("land", "cf3")),
        (8, ("radio", "MISSION", "--seed", "N", "--fallback-lead", "0.75", "0.1667")),
        (10, ("sim", "MISSION", "[--lockstep/--realtime]", "[--max-ticks", "5]")),
        (12, ("advance",)),
        (12, ("kill", "cf1", "--crash")),
        (13, ("dashboard", "--mission", "M", "--connect", "<hub>", "[--record", "PATH]")),
        (28, ("validate", "mission_files/demo.yaml")),
    ]
    mentions = [(c.line, c.words[0]) for c in commands if not c.complete and c.words]
    assert mentions == [(1, "validate"), (1, "kill"), (1, "bench"), (1, "worker"), (2, "patterns"), (2, "launch")]
    assert problems_in([doc]) == []


def test_a_wrong_line_fails_naming_file_line_and_fault(tmp_path: Path) -> None:
    doc = tmp_path / "bad.md"
    doc.write_text(BAD, encoding="utf-8")
    expected = [
        (5, "Got unexpected extra argument(s) (cf3)"),
        (6, "'--phase'"),
        (7, "No such option: --no-such-flag"),
        (8, "No such option: --jsn"),
        (9, "no such command 'kil'"),
        (10, "the next word is the option --record"),
        (11, "Missing argument"),
        (12, "a subcommand is missing"),
        (13, "No such option: --bogus"),
        (1, "No such option: --bogus-option"),
        (1, "no such command 'nosuch'"),
        (1, "'--timeout'"),
    ]
    found = problems_in([doc])
    assert len(found) == len(expected), "\n".join(found)
    for problem, (line, fault) in zip(found, expected):
        assert problem.startswith(f"{doc}:{line}: "), problem
        assert fault in problem, problem
