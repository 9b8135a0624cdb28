"""The flexarm command: a thin layer over the API (every command is a few library calls).

    flexarm run base --out results/base          # the report's base run: data + figures
    flexarm run rigid --out results/rigid        # rigid-body model (Appendix III)
    flexarm run my_arm.toml --set g=0 --table    # a user's scenario file, with overrides
    flexarm init my_arm                          # start your own arm: my_arm.toml, complete and commented
    flexarm config base --set EI=17.04 --toml    # the resolved configuration (TOML that flexarm run reads)
    flexarm list                                 # the bundled scenarios and where their files are
    flexarm modes --n 4 --json                   # eigenvalues, mode constants and modal integrals
    flexarm derive [--check]                     # re-run the symbolic derivation

Exit status: 0 completed, 2 bad input (the message names what and why), 3 a run failed midway, a check
failed or a comparison or sweep had runs that did not complete (outputs kept), or output could not be written
(a full disk), 130 interrupted (Ctrl-C), 141 the output pipe was closed (flexarm modes --json | head).
"""

from __future__ import annotations

import argparse
import copy
import errno
import os
import re
import sys

from .errors import ParameterError, closest_name

#: Exit statuses (documented in the README).
EXIT_OK, EXIT_BAD_INPUT, EXIT_FAILED, EXIT_INTERRUPTED = 0, 2, 3, 130


def plain_text(text: str) -> str:
    """Docstring text as a terminal shows it: reStructuredText roles and literals without their markup."""
    text = re.sub(r":[a-z]+:`~?([^`<]+?)(?:\s*<[^>]+>)?`", r"\1", text)  # :mod:`flexarm.x` -> flexarm.x
    text = re.sub(r"``([^`]+)``", r"\1", text)  # ``flexarm run`` -> flexarm run
    return text


def _named(words, group, mod) -> bool:
    """Whether the command words of a command line (its arguments that are not options) name ``mod``."""
    names = (mod.NAME, *getattr(mod, "ALIASES", []))
    if group:
        return len(words) >= 2 and words[0] == group and words[1] in names
    return bool(words) and words[0] in names


#: The namespace attribute in which one parse (:meth:`_Parser.parse_known_args`) keeps what each option of one
#: value was given (:class:`_GivenOnce`); removed from the namespace the parse returns.
_GIVEN = "_flexarm_given_once"


class _GivenOnce(argparse._StoreAction):
    """An option of one value (argparse's ``store``, every plain ``add_argument`` of a :class:`_Parser`) that
    refuses a second, different value: argparse keeps the last of ``--out a --out b`` without a word.

    argparse calls the action once for each time the option is given, after it has resolved an abbreviation
    (``--ou``), ``-j2`` and ``--out=b`` and converted the value by its type, so the same value twice (``--n 2
    --n 02``) is one value and passes.  A default (the option's own or ``set_defaults``) is never a call, so it
    never counts as given.  Positional arguments are taken once by argparse and stored as before."""

    def __call__(self, parser, namespace, values, option_string=None):
        if self.option_strings:
            given = vars(namespace).setdefault(_GIVEN, {})
            typed = f"{option_string} {_shown_value(values)}"
            if self in given and not _same_value(given[self][1], values):
                option = max(self.option_strings, key=len)  # (--jobs, given as -j)
                raise ParameterError(f"{parser.prog}: {option} is given twice with different values ({given[self][0]} "
                                     f"and {typed}): the last would silently win; give it once")
            given.setdefault(self, (typed, values))
        super().__call__(parser, namespace, values, option_string)


def _shown_value(values) -> str:
    """An option's value as its message shows it: the words of one of several values (``nargs``) between
    spaces."""
    return " ".join(map(str, values)) if isinstance(values, list) else str(values)


def _same_value(a, b) -> bool:
    """Whether two values of one option are the same value (a NaN is the same as a NaN)."""
    return bool(a == b) or _shown_value(a) == _shown_value(b)


class _Parser(argparse.ArgumentParser):
    """flexarm's argument parser: every plain ``add_argument`` is a :class:`_GivenOnce`, and so are those of its
    argument groups (they share its registries) and of its subcommands' parsers (``add_subparsers`` builds them
    of the parser's own class, CPython 3.10 to 3.13)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.register("action", None, _GivenOnce)  # (add_argument without action=)
        self.register("action", "store", _GivenOnce)

    def parse_known_args(self, args=None, namespace=None):
        """argparse's :meth:`~argparse.ArgumentParser.parse_known_args`, each parse starting with none of its
        options given: what :class:`_GivenOnce` kept is removed from the namespace (a namespace given again is
        a new parse; a subcommand's parse, argparse's own namespace, is copied into the command's without it),
        and an option's list (dict, set) default is a copy of it, so that a parse whose command changes it in
        place does not change the next parse's (the parser is built once: :func:`_parser`).

        Parameters
        ----------
        args : list of str, optional
            The command-line words (default ``sys.argv[1:]``).
        namespace : argparse.Namespace, optional
            The namespace to fill (default a new one).

        Returns
        -------
        tuple of (argparse.Namespace, list of str)
            The namespace and the words no argument took.
        """
        namespace = argparse.Namespace() if namespace is None else namespace
        vars(namespace).pop(_GIVEN, None)
        for action in self._actions:  # a list default of this parse its own (the parser is reused: _parser)
            if (isinstance(action.default, (list, dict, set)) and action.dest is not argparse.SUPPRESS
                    and action.dest not in vars(namespace)):
                setattr(namespace, action.dest, copy.copy(action.default))
        try:
            return super().parse_known_args(args, namespace)
        finally:
            vars(namespace).pop(_GIVEN, None)


#: The parsers :func:`_parser` built, by what each depends on: the command modules and which of them the command
#: line named (None: all).  At most a few dozen (one per command, the bare ``flexarm``, all).
_PARSERS: dict = {}


def _parser(argv=None) -> argparse.ArgumentParser:
    """The ``flexarm`` argument parser. With ``argv``, only the options of the command it names are built:
    a command's defaults may come from the module that does its work (``analyze tradeoff`` from
    :mod:`flexarm.analysis.tradeoff`), and building every command's options would import them all.

    Built once per process and command (~3 ms and ~75 gettext look-ups each, paid by every :func:`main` of a
    Python user or a test): a parse changes nothing of the parser (:meth:`_Parser.parse_known_args`), and what
    runs the command is looked up in its module as it runs (:func:`main`), not when the parser was built."""
    from .commands import command_modules

    mods = tuple(command_modules())
    words = None if argv is None else [a for a in argv if not a.startswith("-")]
    named = None if words is None else tuple(_named(words, getattr(mod, "GROUP", None), mod) for mod in mods)
    parser = _PARSERS.get((mods, named))
    if parser is None:
        parser = _PARSERS[mods, named] = _built_parser(mods, named)
    return parser


def _built_parser(mods, named) -> argparse.ArgumentParser:
    """A new ``flexarm`` argument parser of the command modules ``mods``, with the options of those ``named``
    marks (a bool each; None: all of them)."""
    from .commands import GROUP_HELP, GROUP_METAVAR

    ap = _Parser(prog="flexarm", description="Simulate the report's flexible robot arm and servo.",
                 epilog=plain_text(__doc__.split("\n", 2)[2]), formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--version", action="store_true", help="print the version and exit")
    sub = ap.add_subparsers(dest="command", metavar="COMMAND")
    groups = {}
    for index, mod in enumerate(mods):
        group = getattr(mod, "GROUP", None)
        parent = sub
        if group:
            if group not in groups:
                gp = sub.add_parser(group, help=GROUP_HELP.get(group, ""))
                groups[group] = gp.add_subparsers(dest="subcommand",
                                                   metavar=GROUP_METAVAR.get(group, "SUBCOMMAND"))
            parent = groups[group]
        doc = plain_text((mod.__doc__ or "").strip())
        first, _, rest = doc.partition("\n")
        p = parent.add_parser(mod.NAME, help=mod.HELP, description=first.strip(),
                              epilog=rest.strip() or None, formatter_class=argparse.RawDescriptionHelpFormatter,
                              aliases=getattr(mod, "ALIASES", []))
        # "--values -1,2" or "--window -5,2" is a value, not an option: a word starting "-" then a digit (or
        # ".digit") is a negative number, the rule of CPython's argparse from 3.12.7/3.13.1 (before, only "-5"
        # or "-.5" was: "-1,2" ended as "expected one argument"). No flexarm option looks like a negative number.
        p._negative_number_matcher = NEGATIVE_NUMBER
        if named is None or named[index]:
            mod.add_arguments(p)
            _read_floats_as_typed(p)
        p.set_defaults(_module=mod)  # (its execute is looked up as it runs: main)
    return ap


def _float(text: str) -> float:
    """A float option's value: :func:`flexarm.errors.read_float` (``--timeout 1e309`` is refused as typed, not as
    ``inf``); argparse names the type ``float`` in its message of a word that is no number."""
    from .errors import read_float

    return read_float(text)


_float.__name__ = "float"


def _read_floats_as_typed(parser: argparse.ArgumentParser) -> None:
    """Every ``type=float`` option of ``parser`` (its argument groups' too) read by :func:`_float`."""
    for action in parser._actions:
        if action.type is float:
            action.type = _float


#: A command-line word that is a negative number (a value), not an option (CPython >= 3.12.7's rule), or minus
#: infinity (``--output-step -inf`` was "expected one argument", the value unnamed; it now meets the option's own
#: check; no flexarm option is -i...).  ``-nan`` stays the short option -n with its value (``-n5``).
NEGATIVE_NUMBER = re.compile(r"-\.?\d|-inf(inity)?(,|$)", re.IGNORECASE)


def _interrupted_message(args) -> str:
    """The one line printed on Ctrl-C: what was kept and what to do next (the command's own, if it has one)."""
    mod = getattr(args, "_module", None)
    hint = getattr(mod, "interrupted", None)
    text = hint(args) if callable(hint) else "nothing half-written was left"
    return f"flexarm: interrupted; {text}"


class OutputError(OSError):
    """Standard output could not be written (a full disk or device, ``> /dev/full``, an I/O error)."""


class _GuardedOutput:
    """Standard output as the commands see it: a write or flush that fails with an OSError other than a closed
    pipe raises :class:`OutputError`, so that the command line can tell it from any other OSError (a file the
    command writes) and say it in one line.  Everything else is the wrapped stream's."""

    def __init__(self, stream):
        self._stream = stream

    def _guarded(self, call, *args):
        try:
            return call(*args)
        except BrokenPipeError:  # the reader left: the command line's own quiet exit (141)
            raise
        except OSError as exc:
            raise OutputError(exc.errno, exc.strerror) from None

    def write(self, text):
        return self._guarded(self._stream.write, text)

    def flush(self):
        return self._guarded(self._stream.flush)

    def __getattr__(self, name):
        return getattr(self._stream, name)


def _silence_stdout() -> None:
    # Point file descriptor 1 at /dev/null, so that Python's flush of stdout at exit (its buffer still holds
    # what could not be written) neither fails again nor reports it.
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # pragma: no cover - stdout replaced (tests)
        pass


def _quiet_broken_pipe() -> int:
    # The reader went away (``flexarm modes --json | head``): stop quietly.
    _silence_stdout()
    return 141  # 128 + SIGPIPE, what a shell reports for a program stopped by a closed pipe


#: Errors of writing a file that say the disk (or a quota, or a file-size limit) is full: not bad input, and
#: not a bug: the command stops with one line and exit 3, keeping what it wrote before (files are atomic).
_FULL = {getattr(errno, name) for name in ("ENOSPC", "EDQUOT", "EFBIG") if hasattr(errno, name)}
#: Errors that say a path given on the command line cannot name a file at all (a name longer than the file
#: system allows, a loop of symbolic links): bad input, exit 2, wherever the command met it.
_BAD_PATH = {errno.ENAMETOOLONG, errno.ELOOP}
#: Errors that say a place given on the command line cannot be written (permissions, a read-only file system,
#: a pseudo file system such as /sys that os.access does not see as such): bad input, exit 2.
_NOT_WRITABLE = {errno.EACCES, errno.EPERM, errno.EROFS}


def _shown_path(name) -> str:
    text = str(name)
    return repr(text) if len(text) <= 80 else repr(text[:60]) + f" … ({len(text)} characters)"


def _command_of(parser, argv) -> tuple[str, argparse.ArgumentParser, list]:
    """The (sub)command ``argv`` goes to (``analyze`` -> ``frequencies``): its name (``flexarm analyze
    frequencies``), its parser and the words after its name."""
    names, command, words = [], parser, list(argv)
    while True:
        sub = next((a for a in command._actions if isinstance(a, argparse._SubParsersAction)), None)
        word = next((w for w in words if not w.startswith("-")), None) if sub is not None else None
        if sub is None or word not in sub.choices:
            break
        names.append(word)
        command = sub.choices[word]
        words = words[words.index(word) + 1:]
    return " ".join(["flexarm", *names]), command, words


def _unrecognized(parser, argv, extra) -> str:
    """The message for what argparse could not place: the command it was given to, the first such word and the
    command's option it most resembles (``--grdi`` -> ``--grid``: :func:`flexarm.errors.closest_name`, the one
    rule of flexarm's suggestions)."""
    name, command, _ = _command_of(parser, argv)
    first = str(extra[0])
    if not first.startswith("-"):
        return f"{name}: unexpected argument {first!r} (see {name} --help)"
    options = [o for a in command._actions for o in a.option_strings if o.startswith("--")]
    close = closest_name(first.partition("=")[0], options)
    hint = f"; did you mean {close}?" if close else ""
    return f"{name}: unrecognized option {first!r}{hint} (see {name} --help)"


def _subcommand_missing(parser, group: str) -> str:
    """The message for a command group given without its subcommand: the group's choices (it printed the
    top-level help, every command of flexarm, and exit 1)."""
    top = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    inner = next(a for a in top.choices[group]._actions if isinstance(a, argparse._SubParsersAction))
    what = str(inner.metavar or "SUBCOMMAND").lower()
    return f"flexarm {group}: give the {what}: {', '.join(inner.choices)} (see flexarm {group} --help)"


def main(argv=None, program: bool = False) -> int:
    """Run the ``flexarm`` command with ``argv`` (default: ``sys.argv[1:]``); return the exit code.

    ``program``: this is the process's own command (:func:`console_main`): once it is done, Ctrl-C is
    ignored, so the interpreter's exit (which restores the default action of SIGINT, a silent death) cannot
    be killed by a late one after the outputs were written and said."""
    from . import interrupts

    args = None
    previous = interrupts.install()
    stdout = sys.stdout
    sys.stdout = _GuardedOutput(stdout)
    try:
        argv = sys.argv[1:] if argv is None else list(argv)
        parser = _parser(argv)
        args, extra = parser.parse_known_args(argv)
        if extra:  # (argparse's was the top-level usage and "unrecognized arguments: --grdi arm.mp=1")
            raise ParameterError(_unrecognized(parser, argv, extra))
        args._program = program  # the process ends with the command (commands.collector_off_until_exit)
        if args.version:
            from .version import __version__

            print(f"flexarm {__version__}")
            sys.stdout.flush()
            return EXIT_OK
        mod = getattr(args, "_module", None)
        execute = None if mod is None else mod.execute
        if execute is None and getattr(args, "command", None):  # a group (analyze, export) without its subcommand
            raise ParameterError(_subcommand_missing(parser, args.command))
        if execute is None:
            parser.print_help()
            return 1
        code = execute(args)
        sys.stdout.flush()  # a full standard output is said here, not by Python at exit
        if code == EXIT_INTERRUPTED:  # the command dealt with Ctrl-C itself (sweep, compare)
            interrupts.handled()
        else:
            interrupts.check()  # a Ctrl-C swallowed on the way is still a Ctrl-C
        return code
    except ParameterError as exc:
        print(f"flexarm: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        interrupts.handled()
        print(file=sys.stderr)
        print(_interrupted_message(args) if args is not None else "flexarm: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        sys.stdout = stdout
        return _quiet_broken_pipe()
    except OutputError as exc:
        sys.stdout = stdout
        _silence_stdout()
        print(f"flexarm: error: cannot write to standard output: {exc.strerror or exc}", file=sys.stderr)
        return EXIT_FAILED
    except OSError as exc:
        if exc.errno in _BAD_PATH:
            where = f"{_shown_path(exc.filename)}: " if exc.filename else ""
            print(f"flexarm: error: {where}{exc.strerror or exc}: give another path", file=sys.stderr)
            return EXIT_BAD_INPUT
        if exc.errno in _NOT_WRITABLE:
            where = f" {_shown_path(exc.filename)}" if exc.filename else ""
            print(f"flexarm: error: cannot write{where}: {exc.strerror or exc}: give a place you can write (--out); "
                  "what was written before is kept (files are written whole)", file=sys.stderr)
            return EXIT_BAD_INPUT
        if exc.errno not in _FULL:
            raise
        where = f" ({exc.filename})" if exc.filename else ""
        print(f"flexarm: error: writing failed: {exc.strerror or exc}{where}; the file being written was not "
              "(files are written whole), what was written before it is kept", file=sys.stderr)
        return EXIT_FAILED
    except Exception as exc:
        if not interrupts.caused_by(exc):
            raise
        # Ctrl-C inside a class's creation (an import: Python 3.11 wraps what __set_name__ raises in a
        # RuntimeError; seen importing Dask's HLGExpr during `flexarm run`), or dropped by C code that then
        # failed (Matplotlib's Agg: "Invalid bounding box", drawing a run's figures): a traceback and exit 1 it was
        interrupts.handled()
        print(file=sys.stderr)
        print(_interrupted_message(args) if args is not None else "flexarm: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    finally:
        sys.stdout = stdout
        if program:
            interrupts.ignore_from_now()
        else:
            interrupts.restore(previous)


def console_main() -> int:
    """The ``flexarm`` program (its console script and ``python -m flexarm``): :func:`main` with
    ``program=True``."""
    try:
        return main(program=True)
    except KeyboardInterrupt:  # pragma: no cover - in the instant between the command's end and ignoring Ctrl-C
        print("\nflexarm: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    finally:
        _skip_exit_collections()


def _skip_exit_collections() -> None:
    """After a command that turned the cyclic garbage collector off for the rest of the process
    (:func:`flexarm.commands.collector_off_until_exit`: ``flexarm run``, once its simulation is done), exclude
    every object alive now from the collections of the interpreter's exit.

    The outputs are written, closed and said.  Python's finalization still runs (atexit handlers, flushed
    streams, threads joined, modules cleared), but its collections would walk every object the command made
    (Matplotlib's figures, the compiled kernel's tables: ~0.25 s CPU of a ``flexarm run`` with figures) only to
    free memory the process gives back as it ends.  Other commands exit as Python does."""
    import gc

    if not gc.isenabled():
        gc.freeze()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(console_main())
