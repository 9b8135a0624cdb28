"""What the command-line tests check of a refused command: one ``flexarm: error:`` line, exit status 2."""


def one_line_error(capsys, code, *needles) -> str:
    """The single ``flexarm: error:`` line of a command that exited with status 2, holding every needle (no
    traceback on stderr)."""
    err = capsys.readouterr().err
    assert code == 2, err
    assert "Traceback" not in err
    lines = [line for line in err.splitlines() if line.startswith("flexarm: error:")]
    assert len(lines) == 1, err
    for needle in needles:
        assert needle in lines[0], lines[0]
    return lines[0]


def run_in_process(argv):
    """``flexarm ARGV`` run by :func:`flexarm.cli.main` (the entry the console script calls) in this process, its
    standard output and error captured: what ``subprocess.run([sys.executable, "-m", "flexarm", *argv],
    capture_output=True, text=True)`` returns (``returncode``, ``stdout``, ``stderr``), without a second
    interpreter importing flexarm, python-control and the compiled kernels again (~0.5-2 s of CPU a command).
    For a command whose test needs nothing of a process of its own (no signal, no exit of the interpreter, no
    environment or working folder of its own); ``sys.exit`` inside the command is its exit status, as in a process."""
    import contextlib
    import io
    import subprocess

    from flexarm.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main([str(a) for a in argv])
        except SystemExit as exc:  # (argparse's --help, and any command that exits)
            code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    return subprocess.CompletedProcess(list(argv), code, out.getvalue(), err.getvalue())
