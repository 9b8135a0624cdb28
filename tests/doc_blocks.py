"""How the tests read the docs' code blocks: the fenced blocks of a Markdown text and the flexarm commands of its
shell lines, one reading for every test that checks them (tests/test_readme.py: the README's command blocks run
top to bottom; tests/test_doc_snippets.py: every block's Python runs and every command parses), so that a change in
how a doc block is read is made once."""

from __future__ import annotations

import re
import shlex
from typing import NamedTuple

#: A fence's opening or closing line: its indentation, the fence (``` or ~~~, three or more) and the language.
_FENCE = re.compile(r"^(\s*)(`{3,}|~{3,})\s*(\S*)")
#: The languages of fenced blocks that hold command lines (a reader's shell, or text shown as typed).
COMMAND_LANGUAGES = ("bash", "console", "sh", "shell", "text")
#: Tokens that end one command of a shell line and start the next (``a && b | c; d``).
_SEPARATORS = {"&&", "||", "|", ";", "&"}


class Block(NamedTuple):
    """One fenced block: the number of its first code line (1-based), its language (``""`` if none) and its code,
    the fence's indentation removed."""

    start: int
    language: str
    code: str


def fenced_blocks(text: str) -> list[Block]:
    """The fenced blocks of the Markdown ``text``, in order."""
    out, current = [], None
    for number, line in enumerate(text.splitlines(), 1):
        match = _FENCE.match(line)
        if current is None:
            if match:
                current = (number + 1, match.group(3), len(match.group(1)), [])
        elif match and not match.group(3) and match.group(2)[0] == "`":
            start, language, indent, lines = current
            out.append(Block(start, language, "\n".join(s[indent:] for s in lines) + "\n"))
            current = None
        else:
            current[3].append(line)
    return out


def _words(line: str) -> list[str]:
    """The shell words of one line, its comment removed, the operators (``&&``, ``|``, ``>`` …) words of their own."""
    lexer = shlex.shlex(line, posix=True, punctuation_chars=True)
    lexer.whitespace_split = True
    return list(lexer)


def commands(code: str) -> list[list[str]]:
    """The commands of the shell lines ``code``, in order, each as its words: continuation lines joined, a ``$ ``
    prompt and comments removed, a line split at ``&&``, ``||``, ``|``, ``;`` and ``&``, a redirection (``> file``)
    and what follows it left out (it is the shell's)."""
    out = []
    for line in code.replace("\\\n", " ").splitlines():
        line = line.strip().removeprefix("$ ")
        current, redirected = [], False
        for word in [*_words(line), ";"]:
            if word in _SEPARATORS:
                if current:
                    out.append(current)
                current, redirected = [], False
            elif word.startswith(("<", ">")):
                redirected = True  # the rest of this command is the redirection's
            elif not redirected:
                current.append(word)
    return out


def flexarm_commands(code: str) -> list[list[str]]:
    """The flexarm commands of the shell lines ``code`` (see :func:`commands`), each as its words after
    ``flexarm`` (``make_data.py x && flexarm identify y`` gives ``["identify", "y"]``)."""
    return [words[1:] for words in commands(code) if words[:1] == ["flexarm"]]


def command_lines(text: str) -> list[list[str]]:
    """The flexarm commands a reader of the Markdown ``text`` is shown, each as its words after ``flexarm``: those of
    its fenced command blocks (:data:`COMMAND_LANGUAGES`) and of its indented (4-space) blocks outside them."""
    blocks = fenced_blocks(text)
    chunks = [block.code for block in blocks if block.language in COMMAND_LANGUAGES]
    fenced = {block.start + k for block in blocks for k in range(-1, block.code.count("\n") + 1)}
    chunks.append("\n".join(line[4:] for number, line in enumerate(text.splitlines(), 1) if number not in fenced
                            and (re.match(r" {4}(\$ )?flexarm ", line) or line.startswith("        --"))))
    return [words for chunk in chunks for words in flexarm_commands(chunk)]
