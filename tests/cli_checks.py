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
