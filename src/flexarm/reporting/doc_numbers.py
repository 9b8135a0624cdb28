"""The numbers the documentation quotes, generated from the code and checked: no quoted number can go stale.

A generated block in README.md or docs/*.md is delimited by two HTML comments (invisible when rendered)::

    <!-- begin generated compare-fast-nominal (python3 -m flexarm.reporting.doc_numbers --write) -->
    | controller | tip settles to 1 mm [s] | ...
    <!-- end generated compare-fast-nominal -->

and its text is what the block function of that name in :data:`BLOCKS` returns: prose or a table built from a
template whose fields are the numbers a study computes now (the controller comparison, the strain-rate gains,
the LQR and Kalman designs, the shapers, the anti-windup runs, the arm's frequencies).  A statement the text
makes besides its numbers (who wins, what diverges, what never settles) is a :func:`claim` the block checks
while it builds: if the code stops making it true, generating the block fails and says which statement to
rewrite, instead of printing a number that contradicts the sentence around it.

``python3 -m flexarm.reporting.doc_numbers --write`` regenerates every block in place; ``--check`` (and
``tests/test_doc_numbers.py``) compares each block of the documents with the regenerated one: the text
between the numbers must be equal, and each number the block prints from a computed value must lie within
one unit of its last printed digit of the value computed now.  One unit, not a half: a value that sits at a
rounding boundary may print either way on another CPU (numba compiles for the host; the last bits differ),
and the printed precision is chosen above the numerical noise of each quantity (settling times to 0.01 s on
2 ms samples, deflections to three digits of mm where the runs agree to 1e-6 relative, gains to four digits
of a bisection converged to 1e-10), so a difference of more than one unit is a stale number.  Counts, names
and parameters the text states are literal text and must match exactly.

The studies run once per process (cached on the :class:`Context`); the comparison's 25 runs go through the
sweep engine in this process (``jobs=1``) into ``Context.workdir``, so a second call resumes from its
records.  Nothing here is timed: speed figures are measured by ``benchmarks/``, and a block that shows them is rendered
from the dated record a benchmark script wrote (benchmarks/records/; :func:`read_record`).
"""

from __future__ import annotations

import argparse
import math
import re
import string
import sys
import tempfile
import textwrap
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from ..labels import hz  # f = ω/2π, the Hz the docs print beside rad/s, computed

__all__ = ["Number", "Context", "BLOCKS", "DOCUMENTS", "COMMAND", "StaleClaim", "fill", "claim", "generate", "render", "check_text",
           "write_text", "blocks_in", "main"]

ROOT = Path(__file__).resolve().parents[3]
#: The documents with generated blocks (paths relative to the repository root).
DOCUMENTS = ("README.md", "docs/controllers.md", "docs/analysis.md", "docs/model.md", "docs/stepping.md",
             "docs/errata.md", "docs/identification.md", "docs/sweeps.md")
_BEGIN = re.compile(r"^(?P<indent> *)<!-- begin generated (?P<name>[\w.-]+)(?: \((?P<command>[^)]*)\))? -->\n", re.M)
#: The command a block of this module names in its begin marker (a block another tool writes names its own).
COMMAND = "python3 -m flexarm.reporting.doc_numbers --write"
_NUMBER = r"-?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?"


# --------------------------------------------------------------------------- text with numbers

@dataclass(frozen=True)
class Number:
    """A number printed from a computed value: ``text`` as printed, ``value`` as computed."""

    value: float
    text: str


class StaleClaim(AssertionError):
    """A statement a generated block makes is no longer true of the code."""


def claim(condition, statement: str) -> None:
    """Check a statement a block's text makes (raise :class:`StaleClaim` naming it if it no longer holds)."""
    if not condition:
        raise StaleClaim(f"no longer true: {statement} (rewrite the block's text in {__name__})")


def sig(x: float, digits: int = 3) -> str:
    """x to ``digits`` significant digits, trailing zeros kept (1.10, 0.401, 403; 1000 and above as integers)."""
    if abs(x) >= 10**digits:
        return f"{x:.0f}"
    text = f"{x:#.{digits}g}"
    if "e" in text:
        return f"{x:.{digits - 1}e}"
    return text.rstrip(".")



def fill(template: str, **values) -> list:
    """The segments of ``template`` (``str.format`` syntax) with ``values``: a finite float field becomes a
    :class:`Number` (checked with a tolerance), anything else literal text.  A format spec ``s3`` (``{x:s3}``)
    prints three significant digits with trailing zeros (:func:`sig`); ``E2`` two decimals times a power of ten,
    the exponent unpadded (``4.76e-4``)."""
    out = []
    for literal, name, spec, conversion in string.Formatter().parse(template):
        if literal:
            out.append(literal)
        if name is None:
            continue
        value = values[name]
        if isinstance(value, (float, np.floating)) and math.isfinite(value):
            if spec.startswith("s"):
                text = sig(float(value), int(spec[1:]))
            elif spec.startswith("E"):  # {x:E2}: 4.76e-4, the exponent without padding
                mantissa, _, exponent = f"{float(value):.{int(spec[1:])}e}".partition("e")
                text = f"{mantissa}e{int(exponent)}"
            else:
                text = format(float(value), spec)
            out.append(Number(float(value), text))
        else:
            out.append(format(value, spec) if spec else str(value))
    return out


def join(*parts) -> list:
    """Segments of several templates (or segment lists) one after the other."""
    out = []
    for p in parts:
        out.extend([p] if isinstance(p, (str, Number)) else p)
    return out


def listing(items: list) -> list:
    """Segment lists joined as prose: "a", "a and b", "a, b and c"."""
    out = []
    for i, item in enumerate(items):
        if i:
            out.append(" and " if i == len(items) - 1 else ", ")
        out += join(item)
    return out


def render(segments, width: int | None = None) -> str:
    """The text of segments; with ``width``, prose paragraphs and bullets wrapped to it (tables kept whole)."""
    text = "".join(s.text if isinstance(s, Number) else s for s in segments)
    if width is None:
        return text
    out = []
    for para in text.split("\n\n"):
        if para.startswith("|"):
            out.append(para)
            continue
        items = re.split(r"\n(?=- )", para) if para.startswith("- ") else [para]
        out.append("\n".join(textwrap.fill(" ".join(item.split()), width, break_long_words=False,
                                            break_on_hyphens=False, subsequent_indent="  " if item.startswith("- ")
                                            else "") for item in items))
    return "\n\n".join(out)


#: Line width of the generated prose (the docs' own).
WIDTH = 110


def _unit(text: str) -> float:
    """One unit of the last printed digit of a number as printed (``2.43`` -> 0.01, ``1.2e-05`` -> 1e-7)."""
    mantissa, _, exponent = text.lower().partition("e")
    decimals = len(mantissa.partition(".")[2])
    return 10.0 ** (int(exponent or 0) - decimals)


def compare(segments, text: str) -> list[str]:
    """Where ``text`` (a block as the document has it) differs from the generated ``segments``: literal text
    exactly, numbers by more than one unit of their last printed digit (module docstring)."""
    # literal text compared word for word (line breaks are free: the writer wraps prose to WIDTH)
    pattern = "".join(f"({_NUMBER})" if isinstance(s, Number)
                      else r"\s+".join(re.escape(w) for w in re.split(r"\s+", s)) for s in segments)
    match = re.fullmatch(pattern, text, flags=re.S)
    if match is None:
        return ["its text differs from the generated text (not only in the numbers)"]
    problems = []
    numbers = [s for s in segments if isinstance(s, Number)]
    for found, number in zip(match.groups(), numbers):
        if abs(float(found) - number.value) > _unit(found) * (1 + 1e-9):
            problems.append(f"{found} is stale: the code gives {number.value:.6g} (printed {number.text})")
    return problems


# --------------------------------------------------------------------------- documents

def blocks_in(text: str, command: str | None = None) -> list[tuple[str, int, int]]:
    """(name, start, end) of each generated block's content in a document's text (a block indented like its
    begin marker, e.g. inside a list item, ends at its end marker's indentation); with ``command``, only the
    blocks whose begin marker names it (:data:`COMMAND`: this module's; a benchmark script's block is its own)."""
    return [(name, start, end) for name, start, end, _ in _blocks(text, command)]


def _blocks(text: str, command: str | None = None):
    for m in _BEGIN.finditer(text):
        if command is not None and m.group("command") != command:
            continue
        name, indent = m.group("name"), m.group("indent")
        end_marker = f"{indent}<!-- end generated {name} -->"
        end = text.find(end_marker, m.end())
        if end < 0:
            raise ValueError(f"generated block {name!r} has no '{end_marker}'")
        yield name, m.end(), end, indent


def write_text(text: str, context: "Context", only=None) -> str:
    """``text`` with every generated block (or those named in ``only``) regenerated."""
    pieces, last = [], 0
    for name, start, end, indent in _blocks(text, COMMAND):
        if only is not None and name not in only:
            continue
        body = render(generate(name, context), WIDTH - len(indent))
        body = "\n".join(indent + line if line else line for line in body.split("\n"))
        pieces += [text[last:start], body + "\n"]
        last = end
    return "".join(pieces) + text[last:]


def check_text(text: str, context: "Context", only=None) -> list[str]:
    """What is stale in ``text``'s generated blocks (empty: every block is current)."""
    problems = []
    for name, start, end in blocks_in(text, COMMAND):
        if only is not None and name not in only:
            continue
        content = text[start:end].strip()
        problems += [f"{name}: {p}" for p in compare(generate(name, context), content)]
    return problems


def generate(name: str, context: "Context") -> list:
    """The segments of block ``name``."""
    if name not in BLOCKS:
        raise KeyError(f"no generated block named {name!r} (known: {', '.join(sorted(BLOCKS))})")
    return BLOCKS[name](context)


# --------------------------------------------------------------------------- the studies

#: The comparison the docs quote (README's showcase, docs/controllers.md).
COMPARE_CONTROLLERS = "servo,servo+zvd,servo+strain,lqr,lqg"
COMPARE_PERTURB = (("arm.mp", (0.0, 0.07, 0.2)), ("arm.EI", (900.0, 1121.9, 1300.0)))
#: The LQG variants tried on the arms where it diverges (lqg section key -> value).
LQG_VARIANTS = (("ten times the modal process noise (`lqg.modal_disturbance = 1`)", {"lqg.modal_disturbance": 1.0}),
                ("less trust in the gauges (`lqg.strain_intensity = 1e-5`)", {"lqg.strain_intensity": 1e-5}),
                ("more in the encoders (`lqg.encoder_intensity_* = 1e-5`)",
                 {"lqg.encoder_intensity_r": 1e-5, "lqg.encoder_intensity_theta": 1e-5,
                  "lqg.encoder_intensity_phi": 1e-5}))


@dataclass
class Context:
    """The studies the blocks quote, each computed once (``workdir``: where the comparison's sweeps keep their
    records; a temporary folder if None)."""

    workdir: Path | None = None
    _tmp: object = field(default=None, repr=False)

    def folder(self) -> Path:
        if self.workdir is None:
            self._tmp = tempfile.TemporaryDirectory(prefix="flexarm-doc-numbers-")
            self.workdir = Path(self._tmp.name)
        return Path(self.workdir)

    @cached_property
    def compare(self):
        """The fast case's controller comparison, nominal and perturbed (:func:`flexarm.compare.run_compare`)."""
        from ..compare import run_compare

        return run_compare("fast", COMPARE_CONTROLLERS, perturb=list(COMPARE_PERTURB),
                           out=self.folder() / "compare_fast", jobs=1, progress=False, write=False)

    def rows(self, arm: str | None = None) -> dict:
        """Controller label -> row of the comparison on ``arm`` (default nominal)."""
        arm = arm or "nominal"
        return {r["controller"]: r for r in self.compare.rows if r["arm"] == arm}

    @cached_property
    def tradeoff(self) -> dict:
        """``flexarm analyze tradeoff``'s result with its defaults (base-g0, the default scales, 10 s runs sampled every
        5 ms, the report's fast run beside them; :func:`flexarm.analysis.tradeoff.run_tradeoff`, in this process)."""
        from ..analysis.tradeoff import run_tradeoff

        return run_tradeoff(self.folder() / "tradeoff", jobs=1, progress=False)

    @cached_property
    def shaper_design(self) -> dict:
        """The fast case's automatic ZVD design (what ``flexarm shaper fast --type zvd`` prints): per axis the
        impulses, the targeted modes (ω rad/s, Hz, ζ), the delay (s) and the excited modes."""
        from ..design.shaping import AXES, axis_shapers
        from ..scenarios import load_scenario

        shapers, modes = axis_shapers(load_scenario("fast", ["shaper.type=zvd"]))
        return {"axes": {axis: {"impulses": list(shapers[k].times), "duration_s": shapers[k].duration,
                                "targeted": [{"omega_rad_s": m["omega"], "hz": hz(m["omega"]),
                                              "zeta": max(m["zeta"], 0.0)} for m in shapers[k].modes],
                                "excited_modes": modes[k]}
                         for k, axis in enumerate(AXES)}}

    @staticmethod
    def shaper_band(kind: str) -> float:
        """± % of frequency error a shaper of ``kind`` tolerates at 5 % residual vibration (undamped mode)."""
        from ..references.shaping import design_shaper, insensitivity_width

        return 100.0 * insensitivity_width(design_shaper(kind, [(1.0, 0.0)]), 1.0, 0.0, 0.05) / 2.0

    def lqg_variant(self, arm: str, variant: dict):
        """LQG designed on the nominal arm, run on ``arm`` (``KEY=value``) with the ``[lqg]`` values ``variant``."""
        from ..scenarios import load_scenario

        key = arm.partition("=")[0]
        nominal = getattr(load_scenario("fast").arm, key.partition(".")[2])
        overrides = ["controller.type=lqg", "solver.output_step=0.002", arm, f"design.arm_{key.partition('.')[2]}={nominal!r}"]
        return self.run(overrides + [f"{k}={val!r}" for k, val in variant.items()])

    def run(self, overrides, scenario: str = "fast"):
        """One run (compiled where it can), memoised by its overrides."""
        from ..runner import run
        from ..scenarios import load_scenario

        key = (scenario, tuple(overrides))
        cache = self.__dict__.setdefault("_runs", {})
        if key not in cache:
            cache[key] = run(load_scenario(scenario, list(overrides)))
        return cache[key]


def _value(row, metric) -> float:
    from ..compare.report import number

    if row["status"] != "completed":
        return math.inf
    x = number(row.get(metric))
    return math.inf if math.isnan(x) else x


def _arm_phrase(name: str) -> str:
    if name == "nominal":
        return "the nominal arm"
    key, _, value = name.partition("=")
    v = float(value)
    if key == "arm.mp":
        return "no payload" if v == 0 else f"payload {v:g} kg"
    if key == "arm.EI":
        return f"EI {v:g} N·m²"
    return name


def _winners(values: dict) -> list:
    """The smallest finite values, ties within 1 % shared (as flexarm compare names winners)."""
    finite = {k: v for k, v in values.items() if math.isfinite(v)}
    if not finite:
        return []
    best = min(finite.values())
    return [k for k, v in finite.items() if v <= best + 0.01 * abs(best) + 1e-15]


def _cell(x: float, scale: float = 1.0, spec: str = "s3", bold: bool = False, tiny: float | None = None):
    """A table cell: 'never' for inf, '< tiny' below ``tiny`` (in the unit shown), else the number."""
    if math.isinf(x):
        return "never"
    if tiny is not None and x * scale < tiny:
        return f"< {tiny:g}"
    seg = fill("{x:" + spec + "}", x=x * scale)
    return join("**", seg, "**") if bold else seg


# --------------------------------------------------------------------------- blocks: the comparison

_NOMINAL_COLUMNS = (  # metric, scale, spec, tiny
    ("tip_settling_time_band", 1.0, "s3", None), ("tip_settling_time", 1.0, "s3", None),
    ("residual_peak_tip", 1e3, "s3", None), ("tip_late_peak", 1e3, "s3", 0.001), ("tip_peak_total", 1e3, "s3", None),
    ("move_end_time", 1.0, "s3", None))


def compare_intro(c: Context) -> list:
    comp = c.compare
    claim(all(r["status"] in ("completed", "diverged", "failed") for r in comp.rows), "every run is recorded")
    return fill("`flexarm compare fast --perturb arm.mp=0,0.07,0.2 --perturb arm.EI=900,1121.9,1300` (10 s runs "
                "sampled every 2 ms; every controller designed on the nominal arm; {runs} runs: {n} controllers on "
                "{arms} arms, the values equal to the nominal arm's counted once). Nominal arm:",
                runs=str(len(comp.rows)), n=str(len(comp.controllers)), arms=str(len(comp.arms)))


def compare_nominal(c: Context) -> list:
    rows = c.rows()
    labels = [ch.label for ch in c.compare.controllers]
    win = {m: _winners({k: _value(rows[k], m) for k in labels}) for m, *_ in _NOMINAL_COLUMNS}
    efforts = ("peak_F_c", "peak_T_c_theta", "peak_T_c_phi")
    win.update({m: _winners({k: _value(rows[k], m) for k in labels}) for m in efforts})
    out = ["| controller | tip settles to 1 mm [s] | to 2 % [s] | residual tip vibration, peak [mm] | tip error, last 2 s, peak [mm] "
           "| peak tip deflection [mm] | joints settle [s] | overshoot r / θ / φ [%] | peak F_c [N] "
           "| peak T_c,θ / T_c,φ [N·m] |\n|---|---|---|---|---|---|---|---|---|---|\n"]
    for k in labels:
        r = rows[k]
        claim(r["status"] == "completed", f"{k} completes on the nominal arm")
        name = "servo (the report's)" if k == "servo" else k
        out.append(f"| {name} |")
        for metric, scale, spec, tiny in _NOMINAL_COLUMNS:
            out += join(" ", _cell(_value(r, metric), scale, spec, k in win[metric], tiny), " |")
        out += join(" ", fill("{a:.1f} / {b:.1f} / {c:.1f}", a=_value(r, "overshoot_r"), b=_value(r, "overshoot_theta"),
                              c=_value(r, "overshoot_phi")), " |")
        out += join(" ", _cell(_value(r, "peak_F_c"), 1.0, ".0f", k in win["peak_F_c"]), " | ",
                    _cell(_value(r, "peak_T_c_theta"), 1.0, ".1f", k in win["peak_T_c_theta"]), " / ",
                    _cell(_value(r, "peak_T_c_phi"), 1.0, ".1f", k in win["peak_T_c_phi"]), " |\n")
    return _strip_last_newline(out)


def _strip_last_newline(segments: list) -> list:
    if segments and isinstance(segments[-1], str) and segments[-1].endswith("\n"):
        segments[-1] = segments[-1][:-1]
    return segments


def _perturbed_arms(c: Context) -> list[str]:
    return [a.name for a in c.compare.arms]


def _worst(c: Context, label: str, metric: str) -> tuple[float, str]:
    """(worst value over the arms, the arm) of a controller (a run that did not complete counts as inf)."""
    values = [(_value(r, metric), r["arm"]) for r in c.compare.rows if r["controller"] == label]
    return max(values, key=lambda v: v[0])


def _not_completed(c: Context, label: str) -> dict:
    return {r["arm"]: r["status"] for r in c.compare.rows if r["controller"] == label and r["status"] != "completed"}


def compare_worst(c: Context) -> list:
    comp = c.compare
    labels = [ch.label for ch in comp.controllers]
    arms = _perturbed_arms(c)
    robust = {m: _winners({k: _worst(c, k, m)[0] for k in labels})
              for m in ("tip_settling_time_band", "residual_peak_tip", "tip_peak_total")}
    out = fill("Across the {n} arms (payload 0, 0.07, 0.2 kg; EI 900, 1121.9, 1300 N·m²), worst case per controller "
               "(a run that did not complete counts as the worst):\n\n", n=str(len(arms)))
    out.append("| controller | tip settles to 1 mm [s] | residual tip vibration, peak [mm] | peak tip deflection [mm] |\n"
               "|---|---|---|---|\n")
    for k in labels:
        broken = _not_completed(c, k)
        out.append(f"| {k} | ")
        tips = {r["arm"]: _value(r, "tip_settling_time_band") for r in comp.rows if r["controller"] == k}
        never = [a for a, v in tips.items() if math.isinf(v) and a not in broken]
        if broken:
            out.append(f"{_status_phrase(broken)} | – | – |\n")
            continue
        if never:
            finite = sorted((v, a) for a, v in tips.items() if math.isfinite(v))
            out.append(f"never on {len(never)} of {len(arms)} arms" if finite else f"never, on any of the {len(arms)} arms")
            for i, (v, a) in enumerate(finite):
                out += join(" (" if i == 0 else ", ", fill("{v:s3} s", v=v), f" with {_arm_phrase(a)}")
            out.append(") | " if finite else " | ")
        else:
            v, a = _worst(c, k, "tip_settling_time_band")
            out += join(_cell(v, bold=k in robust["tip_settling_time_band"]), f" ({_arm_phrase(a)}) | ")
        for metric in ("residual_peak_tip", "tip_peak_total"):
            v, _ = _worst(c, k, metric)
            out += join(_cell(v, 1e3, bold=k in robust[metric]), " |" if metric == "tip_peak_total" else " | ")
        out.append("\n")
    return _strip_last_newline(out)


def _status_phrase(broken: dict) -> str:
    groups = {}
    for arm, status in broken.items():
        groups.setdefault("diverges" if status == "diverged" else "fails", []).append(_arm_phrase(arm))
    return "; ".join(f"{how} with {' and with '.join(arms)}" if how == "diverges" else f"{how} on {', '.join(arms)}"
                     for how, arms in groups.items())


def _ahead_of_lqr(c: Context, arm: str) -> list:
    """"with <arm> A (x s) and B (y s) settle the tip before LQR (z s)" for an arm where LQR is not first."""
    labels = [ch.label for ch in c.compare.controllers]
    rows = c.rows(arm)
    t = {k: _value(rows[k], "tip_settling_time_band") for k in labels}
    ahead = sorted([k for k in labels if t[k] < t["lqr"]], key=lambda k: t[k])
    return join(f"with {_arm_phrase(arm)} ", listing([join(f"{k} (", fill("{t:s3} s", t=t[k]), ")") for k in ahead]),
                " settles" if len(ahead) == 1 else " settle", " the tip before LQR (", fill("{t:s3} s", t=t["lqr"]), ")")


def _lqr_not_first(c: Context) -> list[str]:
    labels = [ch.label for ch in c.compare.controllers]
    return [a for a in _perturbed_arms(c)
            if "lqr" not in _winners({k: _value(c.rows(a)[k], "tip_settling_time_band") for k in labels})]


def compare_arms(c: Context) -> list:
    """Item: who settles the tip first on each arm (the worst case is not the whole story)."""
    comp = c.compare
    labels = [ch.label for ch in comp.controllers]
    arms = _perturbed_arms(c)
    out = ["Tip settling to 1 mm [s] on each arm (bold: the first on that arm):\n\n",
           "| arm | " + " | ".join(labels) + " |\n|---|" + "---|" * len(labels) + "\n"]
    firsts = {}
    for arm in arms:
        rows = c.rows(arm)
        values = {k: _value(rows[k], "tip_settling_time_band") for k in labels}
        win = _winners(values)
        firsts[arm] = win
        out.append(f"| {_arm_phrase(arm)} | ")
        for i, k in enumerate(labels):
            if rows[k]["status"] != "completed":
                out.append(rows[k]["status"])
            else:
                out += join(_cell(values[k], bold=k in win))
            out.append(" | " if i < len(labels) - 1 else " |\n")
    lqr_first = [a for a in arms if firsts[a] == ["lqr"]]
    others = _lqr_not_first(c)
    worst_v, worst_arm = _worst(c, "lqr", "tip_settling_time_band")
    robust = _winners({k: _worst(c, k, "tip_settling_time_band")[0] for k in labels})
    claim(robust == ["lqr"], "LQR has the best worst-case tip settling over the arms")
    claim(others, "on some arm a controller other than LQR settles the tip first")
    out += fill("\nLQR has the best worst case ({w:s3} s, {arm}) and settles the tip first on {k} of the {n} arms, "
                "not on every one: ", w=worst_v, arm=_arm_phrase(worst_arm), k=str(len(lqr_first)),
                n=str(len(arms)))
    for i, arm in enumerate(others):
        out += join(_ahead_of_lqr(c, arm), "; " if i < len(others) - 1 else ".")
    return out


def compare_verdicts(c: Context) -> list:
    rows = c.rows()
    labels = [ch.label for ch in c.compare.controllers]
    v = {k: {m: _value(rows[k], m) for m in ("tip_settling_time_band", "residual_peak_tip", "tip_peak_total",
                                               "tip_late_peak", "move_end_time", "peak_T_c_theta", "peak_T_c_phi")}
         for k in labels}

    def first(metric, label):
        return _winners({k: v[k][metric] for k in labels}) == [label]

    for m in ("tip_settling_time_band", "residual_peak_tip", "tip_peak_total", "peak_T_c_theta", "peak_T_c_phi"):
        claim(first(m, "lqr"), f"LQR is the best at {m} on the nominal arm")
    robust = {m: _winners({k: _worst(c, k, m)[0] for k in labels})
              for m in ("tip_settling_time_band", "residual_peak_tip", "tip_peak_total")}
    claim(all(r == ["lqr"] for r in robust.values()), "LQR has the best worst case of the three tip measures")
    claim(first("move_end_time", "servo+strain"), "servo+strain settles the joints first")
    ss_tips = [_value(r, "tip_settling_time_band") for r in c.compare.rows if r["controller"] == "servo+strain"]
    claim(all(math.isfinite(t) for t in ss_tips), "servo+strain settles the tip to 1 mm on every arm")
    claim(abs(_value(rows["servo+strain"], "peak_F_c") - _value(rows["servo"], "peak_F_c"))
          <= 0.01 * _value(rows["servo"], "peak_F_c"), "servo+strain has the servo's peak F_c")
    claim(v["servo+strain"]["tip_peak_total"] >= 0.95 * v["servo"]["tip_peak_total"],
          "servo+strain does not reduce the peak deflection")
    claim(math.isinf(v["servo"]["tip_settling_time_band"]) and math.isinf(v["servo+zvd"]["tip_settling_time_band"]),
          "neither the servo nor servo+zvd gets the tip within 1 mm")
    claim(v["servo+zvd"]["tip_late_peak"] < v["servo"]["tip_late_peak"], "ZVD lowers the late tip error a little")
    shaped = c.shaper_design["axes"]["theta"]["targeted"][0]
    zvd_run = c.run(["shaper.type=zvd", "solver.output_step=0.002"])
    r_peak = float(np.max(zvd_run["r"]))
    at_peak = _in_plane_frequency(r_peak)
    lqg_tip = v["lqg"]["tip_settling_time_band"]
    claim(math.isfinite(lqg_tip) and lqg_tip < 1.1 * v["lqr"]["tip_settling_time_band"],
          "LQG matches LQR at the tip on the nominal arm")
    out = fill(
        "- **The tip.** LQR settles the tip to 1 mm first ({lt:s3} s), with the smallest residual vibration ({lr:s3} "
        "mm) and {ratio:.1f} times less peak deflection than the servo ({lp:s3} against {sp:s3} mm), on the "
        "smallest joint torques ({lq1:s3} and {lq2:s3} N·m against {sq1:s3} and {sq2:s3}) — but it measures the full "
        "state, modal coordinates included, which no real arm offers. It has the best worst case across the "
        "perturbed arms ({wt:s3} s, {wr:s3} mm, {wp:s3} mm), though not the first tip on every arm (table above).\n",
        lt=v["lqr"]["tip_settling_time_band"], lr=1e3 * v["lqr"]["residual_peak_tip"],
        ratio=v["servo"]["tip_peak_total"] / v["lqr"]["tip_peak_total"], lp=1e3 * v["lqr"]["tip_peak_total"],
        sp=1e3 * v["servo"]["tip_peak_total"], lq1=v["lqr"]["peak_T_c_theta"], lq2=v["lqr"]["peak_T_c_phi"],
        sq1=v["servo"]["peak_T_c_theta"], sq2=v["servo"]["peak_T_c_phi"],
        wt=_worst(c, "lqr", "tip_settling_time_band")[0], wr=1e3 * _worst(c, "lqr", "residual_peak_tip")[0],
        wp=1e3 * _worst(c, "lqr", "tip_peak_total")[0])
    out += fill(
        "- **The joints, and the best buy.** servo+strain — the report's servo plus one pair of root strain gauges "
        "— settles the joints fastest ({sj:s3} s) and the tip to 1 mm in {st:s3} s, {behind:.2f} s behind LQR, on "
        "every arm (worst {sw:s3} s), with the servo's own structure and peak F_c. It does not reduce the peak "
        "deflection ({spk:s3} against the servo's {sp:s3} mm): that is made by the servo's fast θ and φ "
        "accelerations, which it keeps.\n",
        sj=v["servo+strain"]["move_end_time"], st=v["servo+strain"]["tip_settling_time_band"],
        behind=v["servo+strain"]["tip_settling_time_band"] - v["lqr"]["tip_settling_time_band"],
        sw=_worst(c, "servo+strain", "tip_settling_time_band")[0], spk=1e3 * v["servo+strain"]["tip_peak_total"],
        sp=1e3 * v["servo"]["tip_peak_total"])
    out += fill(
        "- **The report's servo never gets the tip within 1 mm** on the nominal arm: behind the leadscrew θ axis "
        "the in-plane mode ({w:.4g} rad/s, {wh:s4} Hz) is undamped and the tip error stays at {late:s3} mm to the "
        "end of the run.\n", w=shaped["omega_rad_s"], wh=hz(shaped["omega_rad_s"]), late=1e3 * v["servo"]["tip_late_peak"])
    out += fill(
        "- **Input shaping at the goal frequency buys almost nothing here** ({sl:s3} → {zl:s3} mm late error; "
        "still never within 1 mm): the θ move happens while r overshoots to {rp:s3} m, where the in-plane mode is "
        "at {wp:.3g} rad/s ({wph:s3} Hz) instead of the {wg:.4g} rad/s ({wgh:s4} Hz) shaped at the goal, and the coupled r–θ–φ motion excites "
        "the beam nonlinearly; even ZVD's ±{band:.2g} % band does not cover that. Shaping works when the "
        "excitation is at the shaped frequency (tests/test_shaping.py); on a telescoping arm the frequency moves "
        "during the move.\n",
        sl=1e3 * v["servo"]["tip_late_peak"], zl=1e3 * v["servo+zvd"]["tip_late_peak"], rp=r_peak, wp=at_peak,
        wph=hz(at_peak), wg=shaped["omega_rad_s"], wgh=hz(shaped["omega_rad_s"]), band=c.shaper_band("zvd"))
    out += _lqg_verdict(c, v)
    return out


def _lqg_verdict(c: Context, v: dict) -> list:
    broken = _not_completed(c, "lqg")
    claim(broken and all(s == "diverged" for s in broken.values()), "LQG diverges on some perturbed arms")
    out = fill("- **LQG** matches LQR on the nominal arm with encoders and strain gauges only ({t:s3} s, {r:s3} mm), "
               "but it is not robust: designed on the nominal arm, its closed loop diverges with ",
               t=v["lqg"]["tip_settling_time_band"], r=1e3 * v["lqg"]["residual_peak_tip"])
    out.append(" and with ".join(_arm_phrase(a) for a in broken))
    out.append(" (the Kalman filter trusts a model whose in-plane frequency is wrong; LQG has no guaranteed "
               "margins: the tip deflection grows until the model breaks down, status `diverged`). On those arms, ")
    phrases = []
    for label, variant in LQG_VARIANTS:
        outcome = {arm: c.lqg_variant(arm, variant) for arm in broken}
        default = {arm: c.lqg_variant(arm, {}) for arm in broken}
        saved = [a for a, res in outcome.items() if res.status == "completed"]
        if saved:
            arm = saved[0]
            res = outcome[arm]
            late = res.t >= 3.0
            defl = float(np.max(np.hypot(res["tip_V"][late], res["tip_W"][late])))
            text = join(f"{label} keeps the closed loop with {_arm_phrase(arm)} from diverging but leaves ",
                        fill("{d:s3} mm", d=1e3 * defl), " of tip deflection after 3 s")
            rest = [a for a in broken if a not in saved]
            if rest:
                text.append(f" (and diverges with {' and with '.join(_arm_phrase(a) for a in rest)})")
        else:
            claim(all(res.status == "diverged" for res in outcome.values()), f"LQG with {label} diverges too")
            claim(all(outcome[a].t[-1] > default[a].t[-1] for a in broken), f"{label} delays the divergence")
            text = [f"{label} only delays the divergence"]
        phrases.append(text)
    for i, p in enumerate(phrases):
        out += join(p, "; " if i < len(phrases) - 1 else ".")
    return out


def compare_overshoot(c: Context) -> list:
    rows = c.rows()
    over = [_value(r, "overshoot_r") for r in rows.values()]
    import flexarm.scenarios as scenarios

    config = scenarios.load_scenario("fast")
    claim(config.reference.r == config.arm.L2 and min(over) > 0, "every controller's r passes L2")
    return fill("Every controller's r overshoots past L2 = {L2} m ({lo:.0f}–{hi:.0f} %), as the report's own fast run "
                "does: flexarm warns, and for those fractions of a second the inside part of beam 2 has a negative "
                "length (docs/model.md, limitations).", L2=f"{config.arm.L2:g}", lo=min(over), hi=max(over))


def readme_compare(c: Context) -> list:
    rows = c.rows()
    labels = [ch.label for ch in c.compare.controllers]
    v = {k: {m: _value(rows[k], m) for m in ("tip_settling_time_band", "tip_late_peak", "tip_peak_total",
                                               "move_end_time")} for k in labels}
    claim(math.isinf(v["servo"]["tip_settling_time_band"]) and math.isinf(v["servo+zvd"]["tip_settling_time_band"]),
          "neither the servo nor servo+zvd gets the tip within 1 mm")
    claim(_winners({k: v[k]["move_end_time"] for k in labels}) == ["servo+strain"], "servo+strain settles the joints first")
    claim(_winners({k: v[k]["tip_settling_time_band"] for k in labels}) == ["lqr"], "LQR settles the tip first")
    claim(_winners({k: _worst(c, k, "tip_settling_time_band")[0] for k in labels}) == ["lqr"],
          "LQR has the best worst case")
    broken = _not_completed(c, "lqg")
    claim(broken and all(s == "diverged" for s in broken.values()), "LQG diverges on some arms")
    failed = [r for r in c.compare.rows if r["status"] != "completed"]
    claim({r["controller"] for r in failed} == {"lqg"}, "only LQG runs do not complete")
    out = fill(
        "On the report's fast case (nominal arm): the report's servo never brings the tip within 1 mm (the in-plane "
        "mode rings at ±{sl:s3} mm behind the leadscrew); ZVD shaping at the goal frequency does not change that (the "
        "beam's frequency moves as it telescopes); **servo+strain** settles the joints fastest ({sj:s3} s) and the "
        "tip to 1 mm in {st:s3} s; **LQR** (full state) settles the tip first ({lt:s3} s) with {lp:s3} mm of peak "
        "deflection against the servo's {sp:s3} mm, and has the best worst case across payloads 0–0.2 kg and EI "
        "900–1300 ({lw:s3} s) but settles the tip first on only {k} of the {n} arms ",
        sl=1e3 * v["servo"]["tip_late_peak"], sj=v["servo+strain"]["move_end_time"],
        st=v["servo+strain"]["tip_settling_time_band"], lt=v["lqr"]["tip_settling_time_band"],
        lp=1e3 * v["lqr"]["tip_peak_total"], sp=1e3 * v["servo"]["tip_peak_total"],
        lw=_worst(c, "lqr", "tip_settling_time_band")[0],
        k=str(len(_perturbed_arms(c)) - len(_lqr_not_first(c))), n=str(len(_perturbed_arms(c))))
    others = _lqr_not_first(c)
    claim(others, "some arm has another controller settle the tip before LQR")
    out += join("(", _ahead_of_lqr(c, others[0]), "; every arm in docs/controllers.md)")
    out += fill("; **LQG** (encoders + strain gauges) matches it on the nominal arm ({gt:s3} s) but diverges ",
                gt=v["lqg"]["tip_settling_time_band"])
    out.append(" and ".join(f"with {_arm_phrase(a)}" for a in broken))
    out += fill(" (designed on the nominal arm, its tip deflection grows until the model breaks down). So the "
                "showcase above ends with exit status 3: {k} of its {n} runs did not complete (each recorded, with "
                "its time series up to the divergence; the comparison and `compare.html` are complete and count "
                "such a run as the worst on every measure).",
                k=str(len(failed)), n=str(len(c.compare.rows)))
    return out


def sweeps_tradeoff(c: Context) -> list:
    """docs/sweeps.md: what ``flexarm analyze tradeoff`` shows with its defaults (the move end and the residual tip
    vibration against the servo's frequency scale s)."""
    from ..analysis.tradeoff import DEFAULT_SCALES, DEFAULT_SCENARIO
    from ..scenarios import load_scenario

    d = c.tradeoff
    rows = {p["scale"]: p for p in d["points"]}
    claim(tuple(sorted(rows)) == tuple(DEFAULT_SCALES) and all(p["status"] == "completed" for p in rows.values()),
          "every scale's run completes")
    claim(all(d["finding"][k] for k in ("faster_servo_settles_sooner", "faster_servo_leaves_more_rms_vibration",
                                        "faster_servo_leaves_more_peak_vibration")),
          "the faster servo settles sooner and leaves more vibration")
    scales = sorted(rows)
    rms = [float(rows[s]["residual_rms_tip"]) for s in scales]
    steady = [b / a for a, b in zip(rms[:-2], rms[1:-1])]  # up to s = 4
    jump = rms[-1] / rms[-2]
    claim(max(steady) < 3.0 < jump, "the RMS vibration grows steadily up to s = 4 and jumps from s = 4 to 5")
    r1 = float(rows[1.0]["settling_time"]["r"])
    claim(all(abs(s * float(rows[s]["settling_time"]["r"]) / r1 - 1.0) < 1e-3 for s in scales),
          "r settles exactly s times faster")
    phi = {s: float(rows[s]["settling_time"]["phi"]) for s in scales}
    claim(phi[4.0] / phi[5.0] < 1.1 < phi[3.0] / phi[4.0], "φ stops improving near s = 5")
    fast = d["report_fast"]
    claim(abs(float(fast["move_end_time"]) / float(rows[5.0]["move_end_time"]) - 1) < 0.05
          and abs(float(fast["residual_rms_tip"]) / rms[-1] - 1) < 0.05, "the report's fast run lies next to s = 5")
    scenario = load_scenario(DEFAULT_SCENARIO)
    w5 = 5.0 * scenario.servo.omega_phi
    bend = _in_plane_frequency(scenario.reference.r, scenario=DEFAULT_SCENARIO)
    claim(4.0 * scenario.servo.omega_phi < bend < w5, "ω_φ reaches the extended beam's first bending frequency at s = 5")
    return fill("What the model shows ({scenario}, {t_end} s): the move end falls from {m0:.2g} s (s = 0.75) and "
                "{m1:.2g} s (s = 1) to {m5:s3} s (s = 5) while the RMS residual tip vibration grows from {v0:.2g} µm "
                "and {v1:.2g} µm to {v5:.2g} mm; growth is steady up to s = 4 and jumps by {jump:.2g}× from s = 4 to "
                "5, where ω_φ = {w5:g} rad/s ({w5h:s3} Hz) reaches the first bending frequency of the extended beam "
                "({wb:.3g} rad/s, {wbh:s3} Hz at r = {r:g} m). r settles exactly s times faster (its leadscrew loop "
                "is the linear one the servo is designed for); φ stops improving near s = 5 for the same coupling. "
                "The report's fast run (its own gains) lies next to the s = 5 point. This is the report's finding: "
                "the faster servo settles sooner and leaves more vibration.",
                scenario=DEFAULT_SCENARIO, t_end=f"{scenario.solver.t_end:g}",
                m0=float(rows[0.75]["move_end_time"]), m1=float(rows[1.0]["move_end_time"]),
                m5=float(rows[5.0]["move_end_time"]), v0=1e6 * rms[0], v1=1e6 * rms[1], v5=1e3 * rms[-1],
                jump=jump, w5=float(w5), w5h=hz(w5), wb=bend, wbh=hz(bend), r=float(scenario.reference.r))


# --------------------------------------------------------------------------- blocks: the designs

def _in_plane_frequency(r: float, theta: float = 0.0, scenario: str = "fast") -> float:
    """The first flexible frequency of the arm at rest at (r, θ), rad/s (the V mode; at rest V and W coincide
    without gravity)."""
    from ..analysis.modal import modal_analysis
    from ..runner import build_plant
    from ..scenarios import load_scenario

    plant = build_plant(load_scenario(scenario))
    m = modal_analysis(plant, (r, theta, 0.0))
    return float(min(w for w, d in zip(m.frequencies, m.directions) if "V" in d))


def shaper_sensitivity(c: Context) -> list:
    zv, zvd = c.shaper_band("zv"), c.shaper_band("zvd")
    claim(zvd > zv, "ZVD tolerates a wider frequency error than ZV")
    return fill("At 5 % residual vibration ZV tolerates ±{zv:.2g} % error in the frequency, ZVD ±{zvd:.2g} %, at "
                "one more half-period of delay.", zv=zv, zvd=zvd)


def shaper_fast(c: Context) -> list:
    d = c.shaper_design
    axes = d["axes"]
    claim(len(axes["r"]["impulses"]) == 1 and len(axes["phi"]["impulses"]) == 1 and len(axes["theta"]["impulses"]) > 1,
          "the auto design shapes θ only")
    target = axes["theta"]["targeted"]
    claim(len(target) == 1 and target[0]["zeta"] < 1e-6, "θ's shaped mode is one undamped mode")
    claim(not axes["r"].get("excited_modes") or all(m["share"] == 0 for m in axes["r"]["excited_modes"]),
          "r excites no bending at the goal")
    phi = axes["phi"]["excited_modes"][0]
    from ..scenarios import load_scenario

    claim(phi["zeta"] > load_scenario("fast").shaper.max_damping, "φ's flexible mode is damped above max_damping")
    return fill("On the fast case the auto design shapes θ only, at the first in-plane mode of the extended beam "
                "({w:.4g} rad/s, {hz:s3} Hz, undamped behind the leadscrew; ZVD adds {ms:.0f} ms); r excites no "
                "bending at the goal and φ's flexible mode is already damped by the hub (ζ {z:.2g}, above "
                "`max_damping`).", w=target[0]["omega_rad_s"], hz=target[0]["hz"],
                ms=1e3 * axes["theta"]["duration_s"], z=phi["zeta"])


def strain_gains(c: Context) -> list:
    from ..design.strain_feedback import (DAMPING_SHORTFALL, _min_damping, auto_gains, move_damping,
                                               move_loops)
    from ..analysis.modal import eigen_summary
    from ..scenarios import load_scenario

    config = load_scenario("fast", ["controller.type=servo+strain"])
    g_theta, g_phi, report = auto_gains(config)
    claim(g_theta > 0 and g_phi == 0.0, "fast: a positive θ gain and no φ gain")
    loops = move_loops(config)
    best = report["theta"]["best_min_zeta"]
    level = (1.0 - DAMPING_SHORTFALL) * best

    def J(g):
        return move_damping(loops, (g, 0.0))

    # the far end of the plateau: the largest gain still within 1 % of the best (scan up, then bisect)
    lo = math.log10(g_theta)
    step = 0.05
    while J(10 ** (lo + step)) >= level:
        lo += step
    hi = lo + step
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if J(10**mid) >= level else (lo, mid)
    g_end = 10**lo
    # the mode that pins the plateau: the least-damped mode half-way along it (geometric mean)
    g_mid = math.sqrt(g_theta * g_end)
    pin = None
    for loop in loops:
        A = loop.state_matrix((g_mid, 0.0))
        for e in eigen_summary(A, loop.state_names):
            if e["imag"] > 0 and (pin is None or e["zeta"] < pin[0]["zeta"]):
                pin = (e, loop.point)
    claim(abs(pin[0]["zeta"] - best) < 1e-9 and pin[0]["dominant_state"].startswith("q2"),
          "an out-of-plane mode pins the plateau")
    claim(all(abs(_min_damping(l.state_matrix((g_mid, 0.0))) - _min_damping(l.state_matrix((g_theta, 0.0))))
              < 1e-9 for l in loops if np.allclose(l.point, pin[1])), "the θ gain does not move the pinning mode")
    at_gain = min(((e, loop.point) for loop in loops for e in eigen_summary(loop.state_matrix((g_theta, 0.0)),
                                                                             loop.state_names) if e["imag"] > 0),
                  key=lambda m: m[0]["zeta"])
    claim(at_gain[0]["dominant_state"].startswith("q1"), "at the automatic θ gain the least-damped mode is in-plane")
    claim(all(move_damping(loops, (g_theta, g)) <= J(g_theta) + 1e-9 for g in (-1e3, -1e2, -10.0, 10.0, 1e2, 1e3)),
          "no φ gain raises the smallest ζ")
    t_auto = _value(c.rows()["servo+strain"], "tip_settling_time_band")
    far = c.run(["controller.type=servo+strain", f"strain_feedback.gain_theta={g_end!r}", "strain_feedback.gain_phi=0",
                 "solver.output_step=0.002"])
    from ..analysis.metrics import run_metrics

    t_far = float(run_metrics(far, load_scenario("fast"))["tip_settling_time_band"])
    claim(t_far > t_auto, "the tip settles later at the plateau's far end")
    r_pin, theta_pin, _ = pin[1]
    return fill("g_θ = {g:.4g} N·m·s (the smallest ζ along the move {z0:.2g} → {z:.4g}; the best any gain reaches, "
                "{b:.4g}, is held from there to g_θ = {ge:s3} N·m·s by a mode the θ gain cannot move: {dom} at "
                "{w:.4g} rad/s ({wh:s4} Hz) with the joints at r = {r} m, θ = {th} rad), g_φ = 0 (no φ gain raises the "
                "smallest ζ: the least-damped mode is then in-plane, {dg} at {wg:.4g} rad/s ({wgh:s3} Hz) with r = "
                "{rg} m). The tip settles "
                "to 1 mm in {ta:s3} s at the automatic gain, in {tf:s3} s at the plateau's far end.",
                dg=at_gain[0]["dominant_state"].partition("_")[0], wg=at_gain[0]["omega_n"],
                wgh=hz(at_gain[0]["omega_n"]), wh=hz(pin[0]["omega_n"]), rg=f"{at_gain[1][0]:g}",
                g=g_theta, z0=max(report["theta"]["min_zeta_without"], 0.0), z=report["theta"]["min_zeta_along_move"],
                b=best, ge=g_end, dom=pin[0]["dominant_state"].partition("_")[0], w=pin[0]["omega_n"], r=f"{r_pin:g}",
                th=f"{theta_pin:g}", ta=t_auto, tf=t_far)


def lqr_fast(c: Context) -> list:
    from ..analysis.modal import eigen_summary
    from ..design.lqr import lqr_design
    from ..scenarios import load_scenario

    d = lqr_design(load_scenario("fast", ["controller.type=lqr"]))
    modes = eigen_summary(d.A - d.B @ d.K, d.state_names)
    mags = sorted(e["omega_n"] for e in modes)
    slowest = min(modes, key=lambda e: e["omega_n"])
    claim(slowest["dominant_state"].startswith("z_"), "the slowest closed-loop poles are the integrators'")
    inplane = sorted([e for e in modes if e["imag"] > 0 and e["dominant_state"].startswith("q1")],
                     key=lambda e: e["omega_n"])
    claim(len(inplane) == 2 and inplane[1]["zeta"] < 0.05 < inplane[0]["zeta"],
          "LQR damps the first in-plane mode, the second stays lightly damped")
    return fill("Fast-case design: closed-loop |λ| from {lo:.2g} rad/s (integrators, {loh:s2} Hz) to {hi:.3g} rad/s "
                "({hih:s3} Hz); the first in-plane mode moves to {w1:.3g} rad/s ({w1h:s3} Hz) with ζ {z1:.2g}, the "
                "second stays lightly damped ({w2:.3g} rad/s, {w2h:s3} Hz, ζ {z2:.2g}).", lo=mags[0], loh=hz(mags[0]),
                hi=mags[-1], hih=hz(mags[-1]), w1=inplane[0]["omega_n"], w1h=hz(inplane[0]["omega_n"]),
                z1=inplane[0]["zeta"], w2=inplane[1]["omega_n"], w2h=hz(inplane[1]["omega_n"]), z2=inplane[1]["zeta"])


def lqg_encoders(c: Context) -> list:
    from ..design.lqg import measurement, observability
    from ..design.model import design_config, design_plant, goal_linearization, goal_of
    from ..scenarios import load_scenario

    config = design_config(load_scenario("fast", ["controller.type=lqg", "lqg.sensors=encoders"]))
    plant = design_plant(config)
    gl = goal_linearization(plant, goal_of(config))
    _, C, _, _, RN = measurement(config, plant, gl.q)
    modes = observability(gl.A, C, RN, gl.state_names)
    blind = sorted([m for m in modes if m["verdict"] == "unobservable"], key=lambda m: m["omega"])
    claim([m["dominant_state"].partition("_")[0] for m in blind] == ["q11", "q12"],
          "the in-plane modes are the unobservable ones")
    claim(all(m["verdict"] != "unobservable" for m in modes if m["dominant_state"].startswith("q2")),
          "the out-of-plane modes are observable through φ")
    return fill("With `lqg.sensors = \"encoders\"` the in-plane modes (q11 at {w1:.4g} rad/s = {w1h:s4} Hz, q12 at "
                "{w2:.4g} rad/s = {w2h:s4} Hz on the fast arm) are exactly unobservable — the leadscrew θ axis does not feel them — and the design "
                "refuses before the run (exit 2) with an error that says so and what to measure; the out-of-plane "
                "modes are observable through φ.", w1=blind[0]["omega"], w1h=hz(blind[0]["omega"]), w2=blind[1]["omega"],
                w2h=hz(blind[1]["omega"]))


def anti_windup(c: Context) -> list:
    from ..analysis.metrics import run_metrics
    from ..scenarios import load_scenario

    free = c.run([], scenario="rigid")
    asked = float(np.max(np.abs(free["F_c"])))
    over = {}
    for aw in (False, True):
        overrides = ["limits.F_c=4", f"limits.anti_windup={'true' if aw else 'false'}"]
        res = c.run(overrides, scenario="rigid")
        claim(float(np.max(np.abs(res["F_c"]))) <= 4.0 + 1e-9, "the limit holds")
        over[aw] = float(run_metrics(res, load_scenario("rigid", overrides))["overshoot_r"])
    claim(over[True] < over[False], "anti-windup lowers the overshoot")
    return fill("On the rigid arm with F_c limited to 4 N (the servo asks {asked:.2g} N) the r overshoot is "
                "{off:s3} % without anti-windup and {on:.2g} % with it.", asked=asked, off=over[False], on=over[True])


def analysis_frequencies(c: Context) -> list:
    from ..scenarios import load_scenario

    soft = load_scenario("soft")
    w_phi = soft.servo.omega_phi
    lo, hi = 1.0, 2.0
    claim(_in_plane_frequency(lo, scenario="soft") > w_phi > _in_plane_frequency(hi, scenario="soft"),
          "the soft beam's first frequency crosses the φ servo's during the run")
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _in_plane_frequency(mid, scenario="soft") > w_phi else (lo, mid)
    b1, b2 = _in_plane_frequency(1.0, scenario="base-g0"), _in_plane_frequency(2.0, scenario="base-g0")
    s1, s2 = _in_plane_frequency(1.0, scenario="soft"), _in_plane_frequency(2.0, scenario="soft")
    return fill("For the report's arm at rest: base EI = 1121.9 N·m², first pair {b1:.4g} rad/s ({b1h:s4} Hz) at r = "
                "1 m, {b2:.3g} rad/s ({b2h:s3} Hz) at 2 m; soft EI = 17.04 N·m², {s1:.3g} rad/s ({s1h:s3} Hz) at "
                "1 m and {s2:.3g} rad/s ({s2h:s3} Hz) at 2 m — it crosses the φ servo's {wphi} rad/s ({wphih:s3} "
                "Hz) near r = {rc:.2g} m during the run.",
                b1=b1, b1h=hz(b1), b2=b2, b2h=hz(b2), s1=s1, s1h=hz(s1), s2=s2, s2h=hz(s2),
                wphi=f"{w_phi:g}", wphih=hz(w_phi), rc=lo)


#: docs/analysis.md's soft-run boundary: the variants whose s_crit the text says is unchanged (within
#: :data:`SOFT_UNCHANGED`), the gravity variants whose s_crit it quotes.
SOFT_SAME = (["modes.n=1"], ["modes.n=3"], ["modes.n=4"], ["model.axial_stiffening=false"],
             ["model.distributed_load=false"],
             [f"servo.proportional_on_{a}=error" for a in ("r", "theta", "phi")],
             [f"servo.proportional_on_{a}=state" for a in ("r", "theta", "phi")],
             ["axes.r.drive=free"], ["servo.ki_rule=breakaway"])
SOFT_UNCHANGED = 0.005
SOFT_GRAVITY = {"lumped": ["arm.g=9.81"], "distributed": ["arm.g=9.81", "model.gravity_on_beam=distributed"],
                "physical": ["arm.g=9.81", "model.axial_gravity_sign=physical"]}


_SOFT_CONFIGS: dict = {}


def _soft_verdict(overrides, scale: float) -> str:
    from ..analysis.stability import configured, trajectory_stability
    from ..scenarios import load_scenario

    key = tuple(overrides)
    if key not in _SOFT_CONFIGS:
        _SOFT_CONFIGS[key] = load_scenario("soft", list(overrides))
    return trajectory_stability(configured(_SOFT_CONFIGS[key], "servo_scale", scale), details=False)["verdict"]


def _soft_boundary(overrides, lo: float, hi: float, steps: int = 11) -> float:
    """The servo scale s where the soft run's frozen-time map turns unstable (bisection in [lo, hi]; 11 steps
    resolve it to 1/2048 of the bracket, below the printed digits)."""
    claim(_soft_verdict(overrides, lo) != "unstable" and _soft_verdict(overrides, hi) == "unstable",
          f"the soft run {' '.join(overrides) or ''} turns unstable between s = {lo:g} and {hi:g}")
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if _soft_verdict(overrides, mid) == "unstable" else (mid, hi)
    return 0.5 * (lo + hi)


def analysis_soft_boundary(c: Context) -> list:
    from ..analysis.stability import configured, trajectory_stability
    from ..scenarios import load_scenario

    soft = load_scenario("soft")
    claim(_soft_verdict([], 1.0) == "neutral", "soft is neutral")
    s = _soft_boundary([], 1.5, 2.5)
    for variant in SOFT_SAME:
        claim(_soft_verdict(variant, s - SOFT_UNCHANGED) != "unstable" == _soft_verdict(variant, s + SOFT_UNCHANGED),
              f"s_crit unchanged with {' '.join(variant)}")
    free_theta = ["axes.theta.drive=free"]
    claim(_soft_verdict(free_theta, 1.0) == "stable" and _soft_verdict(free_theta, s - SOFT_UNCHANGED) != "unstable"
          == _soft_verdict(free_theta, s + SOFT_UNCHANGED), "a free θ axis: stable, the same s_crit")
    gravity = {k: _soft_boundary(v, 1.5, 2.5) for k, v in SOFT_GRAVITY.items()}
    claim(abs(gravity["lumped"] - gravity["distributed"]) < 0.01, "lumped and distributed gravity: the same s_crit")
    claim(all(_soft_verdict(["axes.phi.drive=leadscrew"], x) != "unstable" for x in (1.0, 1.5, 2.0, 2.5, 3.0)),
          "a leadscrew φ: no instability up to s = 3")
    claim(trajectory_stability(load_scenario("fast"), details=False)["verdict"] == "neutral", "fast is neutral")
    fast_scale = load_scenario("fast").servo.omega_phi / soft.servo.omega_phi
    s_fast = _soft_boundary([f"arm.EI={load_scenario('fast').arm.EI!r}"], 10.0, 20.0)
    above = trajectory_stability(configured(soft, "servo_scale", s + 0.01))["worst_point"]["eigenvalues"]
    claim(max(above, key=lambda e: e["real"])["dominant_state"].partition("_")[0] == "q21",
          "the unstable mode is the first W mode")
    return fill("- `soft` (s = 1, EI = {ei_soft}): **neutral** (not unstable); it turns unstable at s = {s:.2f} (ω_φ = "
                "{w:.1f} rad/s, {wh:.2f} Hz), equivalently at EI = {ei_soft}/{s2:.2f}² = {ei:.2g} N·m² with the report's servo. "
                "Unchanged (s_crit within ±{tol}) with n = 1, 3, 4, axial stiffening off, the eq. 37 load off, any "
                "`proportional_on`, the r axis free, the breakaway gains; a free θ axis damps the V modes too "
                "(stable) with the same s_crit; gravity moves s_crit to {g:.2f} (lumped or distributed) or {gp:.2f} "
                "(physical sign of the axial gravity force); a leadscrew φ decouples the W modes (no instability up "
                "to s = 3).\n"
                "- `fast` (s = {sf}, EI = {ei_fast}): neutral; the boundary at EI = {ei_fast} is s ≈ {sb:.0f}.\n"
                "- The unstable mode is the first W mode (q21 with φ), not q12.",
                ei_soft=f"{soft.arm.EI:g}", s=s, s2=s, w=s * soft.servo.omega_phi, wh=hz(s * soft.servo.omega_phi), ei=soft.arm.EI / s**2,
                tol=f"{SOFT_UNCHANGED:g}", g=gravity["lumped"], gp=gravity["physical"], sf=f"{fast_scale:g}",
                ei_fast=f"{load_scenario('fast').arm.EI:g}", sb=s_fast)


def _signed(x: float, spec: str) -> list:
    """A signed number as the docs print it: the minus sign "−" (U+2212) as text, the magnitude a Number."""
    return join("−" if x < 0 else "", fill("{v:" + spec + "}", v=abs(float(x))))


def _values(*xs, spec: str = ".5f") -> list:
    """Signed numbers separated by commas."""
    return join(*[join(", " if i else "", _signed(x, spec)) for i, x in enumerate(xs)])


def errata_modal_integrals(c: Context) -> list:
    """docs/errata.md's table A: the computed value of every modal constant the report prints (its printed digits
    are typed from the report and checked against these by tests/test_report_coefficients.py)."""
    from ..modes import ClampedFreeModes

    M = ClampedFreeModes(2, 40)
    I = M.integral
    P1, P2, D1, D2 = (0, 1), (0, 2), (1, 1), (1, 2)

    def omxi(f):  # ∫(1 − ξ) f
        return I(0, f) - I(1, f)

    def omxi2(f):  # ∫(1 − ξ)² f
        return I(0, f) - 2 * I(1, f) + I(2, f)

    mid, tip, eps4 = M.midpoint_values(), M.tip_values(), M.eigenvalues**4
    claim(abs(tip[0] - 2) < 1e-12 and abs(tip[1] + 2) < 1e-12, "the tip values are 2 and −2")
    claim(abs(omxi((D1, P1)) - 0.5) < 1e-9 and abs(omxi((D1, P2)) + omxi((D2, P1))) < 1e-9,
          "∫(1−ξ)Φ_1'Φ_1 = 0.5 and ∫(1−ξ)Φ_i'Φ_j antisymmetric")
    pairs = ((D1, D1), (D1, D2), (D2, D2))
    rows = [
        ("0.68, 1.43", "eqs. 38b, 38d, 38e; listing AL1, AL2",
         "Φ_1(1/2), Φ_2(1/2): gravity of the protruding part lumped at its midpoint", _values(*mid, spec=".6f")),
        ("2, −2 (and 4 = 2²)", "payload terms, mp·4 in the listing", "tip values Φ_1(1), Φ_2(1)", ["2, −2"]),
        ("12.362, 485.519", "q11/q12 equations; listing AL10, AL11", "∫Φ_i''² = ε_i⁴ (bending stiffness EI ε⁴/r³)",
         _values(*eps4)),
        ("4.65, −7.38, 32.42", "axial-force terms", "∫Φ_i'Φ_j'", _values(*[I(0, f) for f in pairs])),
        ("3.08, −6.96, 23.77", "axial-force terms", "∫ξΦ_i'Φ_j'", _values(*[I(1, f) for f in pairs])),
        ("1.13, −3, 9.73", "axial-force terms", "½∫ξ²Φ_i'Φ_j'", _values(*[I(2, f) / 2 for f in pairs])),
        ("1.14, 0.182", "eq. 38d/e (eq. 37 load)", "2∫ξΦ_i", _values(2 * I(1, (P1,)), 2 * I(1, (P2,)))),
        ("0.57, 0.09 (0.091)", "eq. 38d/e, φ equation", "∫ξΦ_i", _values(I(1, (P1,)), I(1, (P2,)))),
        ("0.225, −0.02", "eq. 38d/e", "½∫ξ²Φ_i",
         join("**", _signed(I(2, (P1,)) / 2, ".5f"), "** (see B5), ", _signed(I(2, (P2,)) / 2, ".5f"))),
        ("0.78, 0.43", "φ equation (Appendix II)", "∫Φ_i", _values(I(0, (P1,)), I(0, (P2,)))),
        ("0.5, ±0.65 (1.3 = 2×0.65)", "q equations, listing", "∫(1−ξ)Φ_i'Φ_j (sliding of material points)",
         join("0.5, ±", fill("{v:.5f}", v=omxi((D1, P2))))),
        ("0.76, 0.53, 4.34 (1.52, 1.06 = 2×)", "listing A13, A14, A15", "∫(1−ξ)²Φ_i'Φ_j'",
         _values(*[omxi2(f) for f in pairs])),
        ("0.35, −0.25", "φ equation", "∫ξ(1−ξ)Φ_i'", _values(I(1, (D1,)) - I(2, (D1,)), I(1, (D2,)) - I(2, (D2,)))),
        ("0.7035, 2.0314", "eq. 38a (Q_r)", "**none found** (see C4)", ["—"]),
    ]
    out = ["| printed | where in the report | what it is | flexarm value |\n|---|---|---|---|\n"]
    for printed, where, what, value in rows:
        out += join(f"| {printed} | {where} | {what} | ", value, " |\n")
    return _strip_last_newline(out)


def _servo_designs(c: Context) -> dict:
    """The report's servo design (flexarm.analysis.servo_design) of the base and fast scenarios, per axis."""
    if "_servo_designs" not in c.__dict__:
        from ..analysis.servo_design import servo_design
        from ..scenarios import load_scenario

        c.__dict__["_servo_designs"] = {name: servo_design(load_scenario(name)).axes for name in ("base", "fast")}
    return c.__dict__["_servo_designs"]


def errata_breakaway_gains(c: Context) -> list:
    d = _servo_designs(c)
    gains = {name: [a.breakaway_gain for a in axes.values()] for name, axes in d.items()}
    printed = {name: ", ".join(f"{a.ki_report:g}" for a in axes.values()) for name, axes in d.items()}
    return join(_values(*gains["base"], spec="s3"), f" for the base servo (the report: {printed['base']}) and ",
                _values(*gains["fast"], spec="s4"), f" for the fast servo (the report: {printed['fast']}). The default "
                "uses the printed gains (`\"given\"`).")


def errata_settling_times(c: Context) -> list:
    axes = _servo_designs(c)["base"]
    r, theta, phi = axes.values()
    claim(r.proportional_on == "error" and theta.proportional_on == phi.proportional_on == "state",
          "the base servo's r is proportional on the error, θ and φ on the state")
    claim(all(a.zeta == 1.0 for a in axes.values()), "the base servo's loops are critically damped")
    return fill("For a critically damped pair the step response 1 − (1 + ω_n t) e^(−ω_n t) enters the 2 % band "
                "only at ω_n t = {x:.2f}: **{a:.3g} s, {b:.3g} s, {c:.2g} s**; with the integral loops closed (printed "
                "K^I) {lr:.2g} s (r, proportional on the error), {lt:.2g} s (θ) and {lp:.2g} s (φ).",
                x=r.settling_time_inner * r.omega_n, a=r.settling_time_inner, b=theta.settling_time_inner,
                c=phi.settling_time_inner, lr=r.settling_time_loop, lt=theta.settling_time_loop,
                lp=phi.settling_time_loop)


def errata_inertia_gain(c: Context) -> list:
    from ..controllers.integral_state_feedback import breakaway_integral_gain

    r = _servo_designs(c)["fast"]["r"]
    without = breakaway_integral_gain(r.omega_n, r.zeta, 1.0)
    claim(abs(r.breakaway_gain - r.ki_report) < abs(without - r.ki_report), "the inertia's gain is the nearer")
    return fill("The report's own fast-servo gains settle it: the breakaway gain with the inertia is 4mω³/27 = "
                "{k:.1f} N/(m·s) for ω = {w} rad/s ({wh:.2f} Hz; printed {p}); without it, {k0:.1f}. flexarm uses Table 3's "
                "transfer functions.", k=r.breakaway_gain, w=f"{r.omega_n:g}", wh=hz(r.omega_n), p=f"{r.ki_report:g}",
                k0=without)


def errata_two_mass(c: Context) -> list:
    """docs/errata.md D5: flexarm's choice for the report's two-mass model, its free vibration against the servo's ω."""
    from ..models.two_mass import TwoMassSystem
    from ..scenarios import load_scenario

    config = load_scenario("two-mass")
    p = config.two_mass
    free = TwoMassSystem.from_config(config).natural_frequency
    claim(abs(free - math.sqrt(p.stiffness * (1 / p.m_rigid + 1 / p.m_flexible))) < 1e-12 * free,
          "the free vibration is √(k(1/m1 + 1/m2))")
    claim(p.damping == 0.0 and p.x1 == 0.0 and p.x2 == 0.01 and p.zeta == 1.0 and p.gain_rule == "breakaway",
          "no damping, x2(0) = 1 cm, x1(0) = 0, ζ = 1 and the breakaway K^I")
    return fill("flexarm chooses m1 = {m1} kg, m2 = {m2} kg, k = {k} N/m (free vibration √(k(1/m1 + 1/m2)) = {w:.4g} "
                "rad/s ({wh:s3} Hz), {ratio:.2g} times the φ servo's {ws} rad/s ({wsh:s3} Hz)), x2(0) = 1 cm, no "
                "damping (the report's model has none), and the φ servo's ω = {ws} rad/s, ζ = 1 designed, like the "
                "report's servo, on the rigid-body model (mass m1 + m2), with the breakaway K^I. The report's "
                "sentence \"the rigid body controller is then reactivated to bring x1 back\" suggests two phases but "
                "gives no switching time; flexarm keeps the servo on throughout: x2's vibration, undamped in itself, "
                "is drained through the servo's rate feedback on x1 and x1 returns to 0 (Figures 20–21). With the "
                "servo off x2 vibrates forever at {w2:.4g} rad/s ({w2h:s3} Hz; energy conserved). "
                "(`tests/test_two_mass.py`)",
                m1=f"{p.m_rigid:g}", m2=f"{p.m_flexible:g}", k=f"{p.stiffness:g}", w=free, wh=hz(free),
                ratio=free / p.omega, ws=f"{p.omega:g}", wsh=hz(p.omega), w2=free, w2h=hz(free))


def errata_soft_modes(c: Context) -> list:
    """docs/errata.md E3: why the soft run is stable, with the soft beam's bending frequencies at r = 2 m."""
    from ..analysis.modal import modal_analysis
    from ..runner import build_plant
    from ..scenarios import load_scenario

    soft = load_scenario("soft")
    claim(soft.arm.g == 0.0, "the soft run has g = 0")
    m = modal_analysis(build_plant(soft), (2.0, 0.0, 0.0))
    w1, w2 = sorted(w for w, d in zip(m.frequencies, m.directions) if "V" in d)[:2]
    claim(np.all(m.frequencies > 0) and np.all(np.abs(m.growth_rates) < 1e-9 * m.frequencies.max()),
          "a conservative, positive-definite system at rest")
    return fill("Why the model is stable: the servo measures only r, θ, φ; r and θ are self-locking leadscrew axes, "
                "whose motion does not depend on the flexible coordinates (eq. 39–42), so the vertical modes q11, "
                "q12 have no feedback path to any servo; once the rigid motion has settled they obey an undamped, "
                "conservative, positive-definite system (the soft beam's bending frequencies at r = 2 m are {w1:.3g} "
                "and {w2:.2g} rad/s, {h1:s3} and {h2:s2} Hz, no compressive load with g = 0): their free vibration "
                "can neither grow nor decay, only the rigid motion still under way drives them (eq. 37 load, axial "
                "stiffening).", w1=w1, w2=w2, h1=hz(w1), h2=hz(w2))


def errata_fast_gains(c: Context) -> list:
    d = _servo_designs(c)
    fast, base = list(d["fast"].values()), d["base"]
    claim(all(a.ki_report < a.breakaway_gain for a in fast), "each printed fast gain is just below the breakaway gain")
    claim(all(np.all(np.abs(a.closed_loop_poles.imag) < 1e-9) for a in fast), "the fast poles stay real")
    rel = [100 * (a.ki_report / a.breakaway_gain - 1) for a in fast]
    r, theta, phi = base["r"], base["theta"], base["phi"]
    pair = [p for p in theta.closed_loop_poles if p.imag > 1e-9]
    claim(len(pair) == 1 and np.all(np.abs(r.closed_loop_poles.imag) < 1e-9),
          "θ's base gain gives a complex pair, r's real poles")
    claim(all(abs(x) < 0.1 for x in rel), "the printed fast gains are the breakaway gains to 0.1 %")
    return join(fill("Computed {a:.2f}, {b:.2f}, {c:.2f}; printed ", a=fast[0].breakaway_gain, b=fast[1].breakaway_gain, c=fast[2].breakaway_gain),
                ", ".join(f"{a.ki_report:g}" for a in fast), " (",
                join(*[join(", " if i else "", _signed(x, ".2f"), " %") for i, x in enumerate(rel)]), fill(
                    "): not equal to all printed digits, but each below the breakaway gain, so all three closed-loop "
                    "poles of each axis stay real (a choice \"from the neighbourhood of the breakaway point\" on the "
                    "non-oscillatory side). Of the base gains {pp} (φ) is the breakaway gain {bp:.2f} to {dp:.1f} %; "
                    "{pr} (r, ", pp=f"{phi.ki_report:g}", bp=phi.breakaway_gain,
                    dp=abs(100 * (phi.ki_report / phi.breakaway_gain - 1)), pr=f"{r.ki_report:g}"),
                _signed(100 * (r.ki_report / r.breakaway_gain - 1), ".1f"), f" %) and {theta.ki_report:g} (θ, +",
                fill("{t:.1f} %: a slightly complex pair, ", t=100 * (theta.ki_report / theta.breakaway_gain - 1)),
                _signed(pair[0].real, ".2f"), fill(" ± {i:.2f}j 1/s) are \"in the vicinity\". (`tests/test_design.py`)",
                                                   i=pair[0].imag))


def _physical_base(c: Context) -> dict:
    """The base run beside base-physical as flexarm reproduce samples them (every 2 ms): the rows of
    flexarm.analysis.physical.compare_base_runs by quantity, the static sag breakdown, the base run's geometry."""
    if "_physical_base" not in c.__dict__:
        from ..analysis.physical import compare_base_runs, static_sag_breakdown
        from ..scenarios import load_scenario

        overrides = ["solver.output_step=0.002"]
        configs = {name: load_scenario(name, overrides) for name in ("base", "base-physical")}
        base, physical = (c.run(overrides, scenario=name) for name in configs)
        rows = {r["quantity"].partition(" (")[0].partition(" =")[0]: r
                for r in compare_base_runs(base, physical, *configs.values())}
        sag = static_sag_breakdown(*configs.values(), float(base["r"][-1]), float(physical["r"][-1]),
                                   float(configs["base-physical"].reference.theta))
        c.__dict__["_physical_base"] = {"rows": rows, "sag": sag, "geometry": base.metadata["validity"]["geometry"],
                                        "stroke": configs["base-physical"].stroke(),
                                        "stop_stiffness": configs["base-physical"].axes.r.stop_stiffness}
    return c.__dict__["_physical_base"]


def errata_physical_base(c: Context) -> list:
    d = _physical_base(c)
    rows, sag, g = d["rows"], d["sag"], d["geometry"]
    r_max = d["stroke"][1]
    claim(abs(rows["final r"]["physical"] - r_max) < 1e-3, "the physical run ends on the upper stop")
    claim(g["outside_at_end"], "the report's run stays beyond L2 to the end")
    shorter = sag[0]["tip_V"] - sag[1]["tip_V"]  # (V negative down: the shorter beam sags less)
    gravity = sag[1]["tip_V"] - sag[2]["tip_V"]
    claim(shorter < 0 < -gravity or (shorter < 0 and gravity > 0), "the shorter beam takes sag off, gravity adds")
    return fill("The base run on it (`base-physical`, in `flexarm reproduce` with the differences measured, 2 ms "
                "samples) stops on the upper stop at {rmax} m (peak {pk:.3f} m in the elastic contact, {f:.0f} N at "
                "the impact, located by events) instead of overshooting to {over:.3f} m, and its r integrator winds "
                "up against the stop (F_c {fc:.1f} N, z_r {zr:.2f} m·s at t = 10 s), while the report's run stays "
                "beyond L2 from t = {exit:.2f} s to the end ({out:.2f} s outside). Its static sag at the end (mean "
                "tip V over the last second) is {vp:.2f} mm against the report's {vb:.2f} mm: at rest the shorter "
                "beam ({r1:.3f} m instead of {r0:.3f} m) takes {short:.2f} mm off, the distributed gravity adds "
                "{grav:.2f} mm back (+{pct:.0f} %, C2).",
                rmax=f"{r_max:g}", pk=rows["peak r"]["physical"], f=rows["peak end-stop force"]["physical"],
                over=rows["peak r"]["report"], fc=rows["final F_c"]["physical"],
                zr=rows["final r integrator state z_r"]["physical"], exit=g["first_exit"],
                out=rows["time with r beyond L2"]["report"],
                vp=-1e3 * rows["mean tip deflection V over the last second"]["physical"],
                vb=-1e3 * rows["mean tip deflection V over the last second"]["report"],
                r1=sag[1]["r"], r0=sag[0]["r"], short=-1e3 * shorter, grav=1e3 * gravity,
                pct=100 * gravity / -sag[1]["tip_V"])


def model_physical_windup(c: Context) -> list:
    d = _physical_base(c)
    fc = d["rows"]["final F_c"]["physical"]
    claim(fc > 0, "the servo pushes r into the upper stop")
    return fill("`flexarm run base --set model.preset=physical` (scenario `base-physical`, also in `flexarm reproduce` "
                "beside the base run, with the differences measured) keeps r inside its stroke: the report's "
                "reference r = 2 m = L2 leaves no overlap with beam 1, so r stops on the upper stop at L2 − "
                "`arm.min_overlap` = {rmax} m, and the r servo's integrator winds up against the stop for the rest of "
                "the run (F_c grows to {fc:.1f} N by t = 10 s; the stop gives {x:.2f} mm): real behaviour of an integrating "
                "servo whose reference lies outside the stroke, and shown (the run's summary states the contact and "
                "the windup).", fc=fc, x=1e3 * fc / d["stop_stiffness"], rmax=f"{d['stroke'][1]:g}")


def analysis_transient_growth(c: Context) -> list:
    """docs/analysis.md's "What it cannot say": the frozen-time σ(t) along the nominal trajectory."""
    from ..analysis.stability import nominal_trajectory_growth
    from ..scenarios import load_scenario

    g = {name: nominal_trajectory_growth(load_scenario(name)) for name in ("soft", "fast", "base-g0")}
    soft = g["soft"]
    nominal = c.run(["modes.n=0", "solver.output_step=0.05"], scenario="soft")
    r_peak_time = float(nominal.t[int(np.argmax(nominal["r"]))])
    claim(abs(r_peak_time - soft["peak_time"]) <= 0.1 and float(np.max(nominal["r"])) > load_scenario("soft").reference.r,
          "soft's σ peaks as r turns back from its overshoot")
    claim(all(v["peak"] > 0 for v in g.values()), "σ(t) rises above zero on every run")
    return fill("**What it cannot say.** It contains no transient: the step response's rates and accelerations "
                "(Coriolis and centrifugal loads, the eq. 37 load, the report's factor-r coupling, all zero at rest), "
                "the parametric excitation by the changing length r, nor the time variation itself. A frozen-time "
                "eigenvalue test is neither necessary nor sufficient for a time-varying system. "
                "`nominal_trajectory_growth(config)` gives the frozen-time σ(t) along the nominal rigid-body "
                "trajectory with its rates and accelerations: for soft it peaks at +{p:.2f} 1/s at t = {t:.1f} s, "
                "as r turns back from its overshoot (its peak at {tr:.2f} s; a retracting beam gains vibration "
                "energy), and ∫max(σ, 0)dt "
                "= {i:.2f} over the run — a growth factor of at most e^{i2:.3f} ≈ {f:.2f}: transient growth, not "
                "instability (fast: peak {fp:.2f} 1/s, integral {fi:.2f}; base-g0: {bp:.2g}, {bi:.1g}). A \"stable\" "
                "map says a slow motion is stable, not that a fast one is; the nonlinear runs remain the judge of "
                "the transient.", p=soft["peak"], t=soft["peak_time"], i=soft["integrated"], i2=soft["integrated"],
                f=math.exp(soft["integrated"]), fp=g["fast"]["peak"], fi=g["fast"]["integrated"],
                bp=g["base-g0"]["peak"], bi=g["base-g0"]["integrated"], tr=r_peak_time)


def _base_second_mode_hz(c: Context) -> dict:
    """r (m) -> the base arm's second bending frequency at rest (Hz), at r = 1 and 2 m (computed once)."""
    if "_second_mode" not in c.__dict__:
        from ..analysis.modal import modal_analysis
        from ..runner import build_plant
        from ..scenarios import load_scenario

        plant = build_plant(load_scenario("base"))
        c.__dict__["_second_mode"] = {
            r: hz(sorted(w for w, d in zip(m.frequencies, m.directions) if d == "V")[1])
            for r, m in ((r, modal_analysis(plant, (r, 0.0, 0.0))) for r in (1.0, 2.0))}
    return c.__dict__["_second_mode"]


def errata_findings_intro(c: Context) -> list:
    """docs/errata.md E: why the findings are measured on 2 ms samples (the report's grid's Nyquist frequency)."""
    second = _base_second_mode_hz(c)
    nyquist = 0.5 / 0.05
    claim(second[2.0] > nyquist, "the report's grid cannot show the second bending mode")
    return fill("`flexarm reproduce` measures every statement of Section 5 on the runs (`flexarm.analysis.findings`; "
                "the table is in `report.html` and `findings.json`). The runs are sampled every 0.002 s instead of "
                "the report's 0.05 s: the solver's dense output is sampled, so the solution is the same, but the "
                "report's grid (Nyquist frequency {ny} Hz) cannot show the second bending mode (≈ {f2:.0f} Hz at r = "
                "2 m, ≈ {f1:.0f} Hz at r = 1 m). All statements but four agree; the four that do not are C11 "
                "(magnitudes of q11 and q12) and:", ny=f"{nyquist:g}", f2=second[2.0], f1=second[1.0])


def identification_sampling(c: Context) -> list:
    """docs/identification.md's sampling advice: the base arm's second bending frequency at r = 2 m."""
    second = _base_second_mode_hz(c)
    claim(second[1.0] > second[2.0], "the mode is higher at shorter r")
    claim(10 * second[2.0] < 1000.0, "1 kHz is ten times the second mode at r = 2 m")
    return fill("Sample at least ten times the highest mode you fit (the base arm's second bending mode is {f:.0f} "
                "Hz at r = 2 m and higher at shorter r): 1 kHz is right for the base arm.", f=second[2.0])


def _findings(c: Context) -> dict:
    """Key -> :class:`flexarm.analysis.findings.Outcome` of the Section 5 findings docs/errata.md E quotes, measured
    as flexarm reproduce measures them (runs sampled every 2 ms)."""
    if "_findings" not in c.__dict__:
        from ..analysis.findings import FINDINGS, evaluate_findings

        keys = ("phi-difference", "q12-frequency-after-4s", "soft-q12-unstable", "fast-increase-order",
                "fast-flexible-larger")
        chosen = [f for f in FINDINGS if f.key in keys]
        runs = {name: c.run(["solver.output_step=0.002"], scenario=name)
                for name in sorted({s for f in chosen for s in f.scenarios})}
        c.__dict__["_findings"] = {o.key: o for o in evaluate_findings(runs, chosen)}
    return c.__dict__["_findings"]


def errata_findings_phi(c: Context) -> list:
    o = _findings(c)["phi-difference"]
    v = o.values
    claim(o.verdict == "disagree" and v["max_abs_dphi"] > 1e-4 > 1e-6 > v["max_abs_dphi_after_8s"],
          "during the motion |Δφ| is of order 10⁻³ or 10⁻⁴ rad, below 10⁻⁶ only once settled")
    claim(round(math.log10(v["max_abs_dphi"])) == -3, "the largest |Δφ| is of order 10⁻³ (round(log10))")
    return join("An angle given in metres; read as radians, flexarm's |φ_base − φ_rigid| is ",
                _power(v["max_abs_dphi"]), fill(" rad at t = {t:.1f} s (order 10⁻³) and falls below ",
                                                t=v["t_of_max"]),
                _power(v["max_abs_dphi_after_8s"]), " rad only after 8 s.")


def _power(x: float) -> list:
    """x as the errata print it: two significant digits times a power of ten (5.3e-4)."""
    return fill("{x:E1}", x=x)


def errata_findings_q12(c: Context) -> list:
    o = _findings(c)["q12-frequency-after-4s"]
    v = o.values
    second = 2 * math.pi * _base_second_mode_hz(c)[2.0]
    claim(o.verdict == "disagree" and v["omega_4_10"] > v["omega_1_4"], "q12's frequency rises after 4 s")
    claim(abs(v["omega_4_10"] - second) < 0.01 * second, "after 4 s q12 vibrates at the 2 m beam's second frequency")
    claim(v["report_grid_hz_4_10"] < v["report_grid_hz_1_4"], "the aliased frequency falls")
    return fill("flexarm's q12 vibrates at {a:.0f} rad/s ({ah:.1f} Hz) over 1–4 s and {b:.1f} rad/s ({bh:.2f} Hz) over "
                "4–10 s: the frequency *rises*, to the second bending frequency of the 2 m beam at rest ({w:.1f} "
                "rad/s, {wh:.2f} Hz, linear analysis). "
                "It is lower during the motion because r overshoots to {r:.2f} m (C7: a longer beam), not because of "
                "centrifugal stiffening, which is negligible (φ̇ ≲ 0.3 rad/s). Sampled on the report's 0.05 s grid "
                "the same signal aliases to |f − 20 Hz · round(f/20 Hz)|: its apparent frequency falls from "
                "{h1:.1f} Hz to {h2:.1f} Hz after 4 s.", a=v["omega_1_4"], ah=hz(v["omega_1_4"]), b=v["omega_4_10"],
                bh=hz(v["omega_4_10"]), w=second, wh=hz(second),
                r=v["r_max"], h1=v["report_grid_hz_1_4"], h2=v["report_grid_hz_4_10"])


def errata_findings_soft(c: Context) -> list:
    o = _findings(c)["soft-q12-unstable"]
    v = o.values
    claim(o.verdict == "disagree" and v["q12"]["class"] == v["q11"]["class"] == "bounded"
          and all(v[k]["class"] == "decaying" for k in ("phi", "q21", "q22")),
          "q12 and q11 bounded, φ, q21, q22 decaying")
    ratio = v["q12_half_range_after_2"] / v["q12_half_range_0_1"]
    claim(1.5 < ratio < 3, "q12's amplitude about doubles during the motion")

    def rate(k, spec):
        return join(_signed(v[k]["rate"], spec), fill(" ± {e:" + spec + "}", e=v[k]["stderr"]))

    return join("flexarm's soft run is bounded: envelope growth rates over 2–10 s are q12 ", rate("q12", ".3f"),
                " 1/s (bounded), q11 ", rate("q11", ".2f"), " (bounded), φ ", rate("phi", ".2f"), ", q21 ",
                rate("q21", ".2f"), ", q22 ", rate("q22", ".2f"), " 1/s (decaying). ",
                fill("q12's amplitude grows ×{x:.1f} during the motion (", x=ratio), _power(v["q12_half_range_0_1"]),
                " m over 0–1 s to ", _power(v["q12_half_range_after_2"]), " m) and then stays constant.")


def errata_findings_fast(c: Context) -> list:
    inc, big = _findings(c)["fast-increase-order"], _findings(c)["fast-flexible-larger"]
    claim(inc.verdict == "agree" and all(inc.values[k]["order"] == -2 for k in ("q11", "q21")),
          "both increases are of order 10⁻²")
    claim(all(big.values[k]["growth_after_4s"]["class"] != "growing" for k in ("q11", "q21")),
          "after the motion the fast run's amplitudes do not grow")
    return join("flexarm reads it as the increase of the peak deflection in metres: ", _power(inc.values["q11"]["increase"]),
                " m (q11) and ", _power(inc.values["q21"]["increase"]), " m (q21), both of order 10⁻² by "
                "round(log10), so it agrees; the amplitudes are ",
                fill("{a:.0f}× and {b:.0f}× those of the g = 0 base run.", a=big.values["q11"]["ratio"],
                     b=big.values["q21"]["ratio"]),
                " In flexarm they do not grow in time after the motion: the increase is in the excitation.")


#: docs/model.md's spinning beam (the case of tests/test_physical_events.py): a 10 m beam spun at 3 rad/s without
#: the axial stiffening, on the reference path (which locates the deflection limits within a step).
SPINNING = ["model.axial_stiffening=false", "model.distributed_load=false", "arm.L2=10", "arm.g=0", "initial.r=10",
            "initial.q2=[0.001, 0.0]", "axes.r.drive=prescribed", "axes.theta.drive=prescribed", "initial.theta=0",
            "axes.phi.drive=prescribed", 'axes.phi.motion={profile="ramp", rate=3.0}', "solver.backend=reference"]


def model_spin(c: Context) -> list:
    res = c.run(SPINNING, scenario="base")
    warned = [e["time"] for e in res.events if e["kind"] == "small_deflection"]
    claim(res.status == "diverged" and res.events[-1]["kind"] == "diverged" and warned,
          "the spinning beam warns, then stops as diverged")
    return fill("(A 10 m beam spinning at 3 rad/s without the axial stiffening, whose in-plane mode the spin softens "
                "to ω² = ω0² − Ω² < 0, used to end \"completed\" with a tip deflection of 6.6e7 m; it now warns at "
                "{w:.2f} s and ends as diverged at {d:.2f} s, exit 3 from `flexarm run`, "
                "`tests/test_physical_events.py`.)", w=warned[0], d=res.events[-1]["time"])


def model_base_geometry(c: Context) -> list:
    res = c.run([], scenario="base")
    g = res.metadata["validity"]["geometry"]
    claim(g["left"] and g["outside_at_end"] and not g["came_back"] and res.solver_stats["backend"] == "compiled",
          "the base run leaves L2 and is still outside at the end (default, compiled path)")
    return fill("The report's base run leaves at {e:.3f} s, peaks at {p:.4f} m near {t:.2f} s (on the 0.05 s output "
                "samples: the compiled path, the default, does not locate the peak between them) and is still "
                "outside at 10 s ({o:.2f} s outside).", e=g["first_exit"], p=g["peak_r"], t=g["peak_time"],
                o=g["time_outside"])


def _power_of_ten(x: float, decimals: int) -> str:
    """A literal parameter as the docs print it: ``1.73e-4``."""
    mantissa, _, exponent = f"{x:.{decimals}e}".partition("e")
    return f"{mantissa}e{int(exponent)}"


def model_ei1(c: Context) -> list:
    """docs/model.md's "EI1": beam 1 as the aluminium sleeve of beam 2 (closed forms of the report's parameters)."""
    from ..models.case1.constants import ALUMINIUM_E, tube_flexural_rigidity
    from ..parameters import default_config

    a = default_config().arm
    tube = tube_flexural_rigidity(a.m1, a.L1, a.rho, a.A2, a.EI)
    claim(abs(a.EI1 - tube["EI1"]) < 1.0, "arm.EI1's default is the sleeve's EI1 (to 1 N·m²)")
    spread = [tube_flexural_rigidity(a.m1, a.L1, a.rho, a.A2, a.EI, E)["EI1"] / tube["EI1"] - 1 for E in (69e9, 71e9)]
    return fill("**EI1.** The report gives none. `arm.EI1` defaults to {ei1} N·m²: beam 2 is aluminium (ρ = {rho} "
                "kg/m³, E = {E} GPa), and its printed A2 = {A2} m² and EI = {EI} N·m² make it a tube of outer radius "
                "{ro2:.2f} mm, wall {w2:.2f} mm (I/A = (R_o² + R_i²)/4, A = π(R_o² − R_i²)); beam 1 is the sleeve it "
                "slides in, of the same aluminium, bore = beam 2's outer radius, area m1/(ρL1) = {A1:E2} m² from the "
                "report's m1 = {m1} kg and L1 = {L1} m: outer radius {ro1:.2f} mm, wall {w1:.2f} mm, I1 = {I1:E2} "
                "m⁴, EI1 = {EI1:.0f} N·m² = {ratio:.2f} EI2 (`flexarm.models.case1.constants.tube_flexural_rigidity`; "
                "E = 69–71 GPa moves it ±{spread:.1f} %). Case 1 needs L1 > 0.",
                ei1=f"{a.EI1:g}", rho=f"{a.rho:g}", E=f"{ALUMINIUM_E / 1e9:g}", A2=_power_of_ten(a.A2, 2), EI=f"{a.EI:g}",
                ro2=1e3 * tube["outer_radius_2"], w2=1e3 * (tube["outer_radius_2"] - tube["inner_radius_2"]),
                A1=tube["A1"], m1=f"{a.m1:g}", L1=f"{a.L1:g}", ro1=1e3 * tube["outer_radius_1"], w1=1e3 * tube["wall_1"],
                I1=tube["I1"], EI1=tube["EI1"], ratio=tube["EI1"] / a.EI, spread=100 * max(abs(x) for x in spread))


def strain_half_depth(c: Context) -> list:
    """docs/controllers.md's root strain gauges: the default h/2, the outer radius of a thin-walled tube."""
    from ..models.case1.constants import ALUMINIUM_E
    from ..parameters import default_config

    config = default_config()
    h2, a = config.sensors.strain_half_depth, config.arm
    R = math.sqrt(2 * a.EI / (ALUMINIUM_E * a.A2))
    claim(abs(h2 - R) < 5e-5, "the default strain_half_depth is R = √(2 EI/(E A2)) to its printed digits")
    return fill("`strain_half_depth`, default {h2} m: the outer radius of a thin-walled aluminium tube (E = {E} GPa) "
                "with the report's A2 and EI, R = √(2 EI/(E A2)) = {R:.4f} m.", h2=f"{h2:g}", E=f"{ALUMINIUM_E / 1e9:g}",
                R=R)


#: docs/model.md's case-1 frequencies: the protruding lengths they are quoted at (m; the base run's 1 → 2 m and
#: the shortest of the case-1 study, flexarm.analysis.case1.R_VALUES).
CASE1_R = (0.5, 1.0, 2.0)


def _case1_study(c: Context) -> dict:
    """Case 1 against case 2 (flexarm.analysis.case1): first two V frequencies at :data:`CASE1_R` and the static
    sag at r = 2 m, for the report's beam 1 and EI1 × 4 and ÷ 4 (computed once per context)."""
    if "_case1" not in c.__dict__:
        from ..analysis.case1 import frequency_curves, sag_curves
        from ..scenarios import load_scenario

        case1, case2 = load_scenario("base-case1"), load_scenario("base")
        c.__dict__["_case1"] = {"frequencies": frequency_curves(case1, case2, r_values=CASE1_R),
                                "sag": sag_curves(case1, case2, r_values=(2.0,))}
    return c.__dict__["_case1"]


def model_behind_pivot(c: Context) -> list:
    """docs/model.md's "Behind the pivot": the tail of beam 2 behind the clamp and its cantilever frequency."""
    from ..parameters import default_config

    a = default_config().arm
    base = c.run([], scenario="base")
    tail = a.L2 - a.L1 - float(np.min(base["r"]))
    beta_l = 1.8751040687119611  # the first root of cos βL cosh βL = −1 (clamped–free)
    cantilever = beta_l**2 * math.sqrt(a.EI / (a.rho * a.A2 * tail**4))
    f = _case1_study(c)["frequencies"]
    first = {r: w[0] for r, w in zip(f["r"], f["case1"]["1"]["V"])}
    lo, hi = first[2.0], first[1.0]
    claim(cantilever > 3 * hi, "the tail's cantilever frequency is far above the arm's first ones")
    peak = base.metadata["validity"]["geometry"]["peak_r"]
    claim(peak > a.L2, "the report's base run overshoots L2")
    return fill("**Behind the pivot.** For r < L2 − L1 ({d} m for the report's arm, so for most of the base run) "
                "beam 2's inner end is behind the pivot (case 2 already places the inside part's centre at "
                "L1 − (L2 − r)/2 < L1). Only the part inside beam 1 (x ≥ 0) bends with it; the tail x < 0 is rigid: "
                "it passes the clamp at O, where beam 1's deflection and slope vanish, and as a cantilever of beam "
                "2 alone behind the clamp (at most {tail:.2f} m in the base run) its first frequency, {w:.0f} rad/s "
                "({wh:.0f} Hz), is far above the arm's first ones ({lo:.0f}–{hi:.0f} rad/s, {loh:.1f}–{hih:.1f} Hz, at "
                "r = 2 m and 1 m). At r = L2 − L1 the "
                "Lagrangian, M and its first derivatives are continuous (deflection and slope vanish at the pivot); "
                "only the r-component of the overlap's strain force has a kink. For r > L2 (the report's base run "
                "overshoots to {peak:.3f} m; no physical arm) the overlap is empty and the negative length L2 − r is "
                "a rigid rod, exactly case 2's continuation (continuing the overlap integrals instead would give "
                "beam 1's modes a negative mass and a singular M).",
                d=f"{a.L2 - a.L1:g}", tail=tail, w=cantilever, wh=hz(cantilever), lo=lo, hi=hi, loh=hz(lo),
                hih=hz(hi), peak=peak)


def model_case1_changes(c: Context) -> list:
    """docs/model.md's "What it changes": case 1's frequencies and static sag against case 2's."""
    study = _case1_study(c)
    f, sag = study["frequencies"], study["sag"]
    r = f["r"]

    def below(factor, mode, at):
        k = r.index(at)
        return 100 * (1 - f["case1"][factor]["V"][k][mode] / f["case2"]["V"][k][mode])

    claim(below("1", 0, 2.0) < below("1", 0, 0.5) and below("1", 1, 2.0) < below("1", 1, 0.5),
          "the frequencies fall most at the shortest r")
    claim(below("4", 0, 2.0) < below("1", 0, 2.0) < below("0.25", 0, 2.0), "a stiffer beam 1 is closer to case 2")
    grows = 100 * (sag["case1"]["1"][0] / sag["case2"][0] - 1)
    claim(grows > 0, "the sag grows")
    return fill("**What it changes.** For the report's arm (`flexarm reproduce`, section \"Both beams flexible\"): "
                "with the report's beam 1 the first flexible frequency is {a:.1f} % (r = 2 m) to {b:.1f} % (r = 0.5 "
                "m) below case 2's, the second {c2:.1f}–{d2:.1f} %; the static tip sag grows by {sag:.0f} % at r = 2 m. "
                "With beam 1 four times stiffer the first frequency is {stiff:.1f} % low at r = 2 m, four times "
                "softer {soft:.1f} % low.", a=below("1", 0, 2.0), b=below("1", 0, 0.5), c2=below("1", 1, 2.0),
                d2=below("1", 1, 0.5), sag=grows, stiff=below("4", 0, 2.0), soft=below("0.25", 0, 2.0))


# --------------------------------------------------------------------------- blocks rendered from benchmark records

#: The benchmark records the docs' speed figures are rendered from (benchmarks/records/, written by the scripts'
#: ``--record``): machine-dependent, dated measurements, never rerun here; a block equals its record's rendering.
#: So are the results of runs this module does not repeat (the stability map's nonlinear checks): dated, and the
#: part that is cheap to compute again (the linear growth rates) checked against the code's.
RECORDS = ROOT / "benchmarks" / "records"


def read_record(name: str) -> dict:
    """The measurements (JSON) of the record ``benchmarks/records/NAME.md``."""
    import json

    text = (RECORDS / f"{name}.md").read_text(encoding="utf-8")
    return json.loads(text.split("```json\n", 1)[1].split("\n```", 1)[0])


def controllers_speed_table(data: dict) -> str:
    """docs/controllers.md's speed table of the measurements of benchmarks/bench_controllers.py (``measure()``)."""
    rows = data["rows"]
    base = rows[0]
    if base["label"] != "servo":
        raise ValueError("the record's first row must be the report's servo")
    out = [f"Recorded {data['date']} by `PYTHONPATH=src python3 benchmarks/bench_controllers.py --record` "
           f"(benchmarks/records/bench_controllers.md: commit {data['commit']}, {data['machine']}, load average "
           f"{data['load']:.2f} on a shared machine; {data['t_end']:g} s fast-case runs, medians of {data['repeat']}; "
           "CPU times, s, are the reliable column here, wall in brackets):", "",
           "| controller | path | steps | sim CPU (wall) | design CPU, cached | design CPU, cold | total CPU (wall) "
           "| sim / servo | total / servo | sim + cold design / servo |", "|---|---|---|---|---|---|---|---|---|---|"]

    def ratio(r, k):
        x = r[k][1] / base[k][1]
        return "1" if r is base else f"{x:.2f}"

    for r in rows:
        out.append(f"| {r['label']} | {r['path']} | {r['steps']} | {r['sim'][1]:.3f} ({r['sim'][0]:.3f}) | "
                   f"{r['design'][1]:.3f} | {r['cold'][1]:.3f} | {r['total'][1]:.3f} ({r['total'][0]:.3f}) | "
                   f"{ratio(r, 'sim')} | {ratio(r, 'total')} | {ratio(r, 'first')} |")
    met = [r["label"] for r in rows[1:] if r["path"] == "compiled" and r["sim"][1] / base["sim"][1] <= data["target"]]
    missed = [r["label"] for r in rows[1:] if r["label"] not in met]
    verdict = ("**met** by every controller" if not missed else
               f"met by {', '.join(met) or 'none'} and **not met** by {', '.join(missed)} in this record")
    out += ["", f"The target (sim within {data['target']:g}× of the report servo, on the compiled path) is {verdict}."]
    return "\n".join(out)


def controllers_speed(c: Context) -> list:
    data = read_record("bench_controllers")
    steps = {r["label"]: r["steps"] for r in data["rows"]}
    claim(steps["lqg"] > steps["servo"], "LQG (its estimator poles the fastest) takes more steps than the servo")
    claim(steps["servo+strain"] < 0.65 * steps["servo"], "strain-rate feedback about halves the steps")
    return [controllers_speed_table(data)]


#: How closely a recorded linear growth rate must equal the code's now (relative; absolute, 1/s): eigenvalues of
#: the same Jacobian, no integration, differ by rounding (a neutral σ is zero to ~1e-15 1/s).
MAP_SIGMA_RTOL, MAP_SIGMA_ATOL = 1e-6, 1e-9
#: How closely the nonlinear growth must follow the linear one for the text's "agree" (relative).
MAP_AGREE = 0.1


def analysis_map_checks(c: Context) -> list:
    """docs/analysis.md's "What the map can say": the perturbation checks and the whole soft runs with the servo
    scaled, rendered from benchmarks/stability_checks.py's record; the linear growth rates computed again."""
    from ..analysis.modal import configured
    from ..analysis.stability import trajectory_stability
    from ..scenarios import load_scenario

    data = read_record("stability_checks")
    checks = {ch["scale"]: ch for ch in data["checks"]}
    runs = {r["scale"]: r for r in data["runs"]}
    stopped = data["stopped"]
    claim(data["scenario"] == "soft" and set(checks) == {3.0, 2.0, 1.0} and set(runs) == {1.5, 2.0, 3.0},
          "the record checks soft x 3, x 2 and x 1 and runs soft x 1.5, x 2 and x 3")
    soft = load_scenario("soft")
    final = [soft.reference.r, soft.reference.theta, soft.reference.phi]
    for scale, ch in checks.items():
        config = configured(soft, "servo_scale", scale)
        now = trajectory_stability(config, points=1, details=False)["growth_rate"]  # the final configuration
        claim(ch["rigid"] == final and ch["status"] == "completed", f"soft x {scale:g} is checked at r = 2 m, θ = φ = "
              "0.5 rad, and its check completes")
        claim(abs(ch["linear_growth_rate"] - now) <= MAP_SIGMA_RTOL * abs(now) + MAP_SIGMA_ATOL,
              f"the record's linear σ of soft x {scale:g} is the code's ({now:.6g} 1/s now): rerun "
              "`benchmarks/stability_checks.py --record`")
        if scale > 1:
            claim(abs(ch["nonlinear_growth_rate"] / ch["linear_growth_rate"] - 1) < MAP_AGREE,
                  f"the simulation of soft x {scale:g} grows at about σ")
            path = trajectory_stability(config, details=False)["growth_rate"]
            claim(abs(path - now) <= MAP_SIGMA_RTOL * abs(now), f"the map's σ of soft x {scale:g} is the final "
                  "configuration's")
    claim(abs(checks[1.0]["linear_growth_rate"]) <= MAP_SIGMA_ATOL and abs(checks[1.0]["amplification"] - 1) < 1e-3,
          "soft itself neither grows nor decays")
    for scale, r in runs.items():
        now = trajectory_stability(configured(soft, "servo_scale", scale), points=1, details=False)["growth_rate"]
        claim(r["status"] == "completed" and r["t_end"] == 20.0, f"the run of soft x {scale:g} completes its 20 s")
        claim(abs(r["final_growth_rate"] - now) <= MAP_SIGMA_RTOL * abs(now) + MAP_SIGMA_ATOL,
              f"the record's σ of the final configuration of soft x {scale:g} is the code's ({now:.6g} 1/s now)")
    claim(runs[1.5]["peaks"][-1] < runs[1.5]["peaks"][0], "q21 decays at scale 1.5")
    claim(all(abs(runs[s]["growth_rate"] / runs[s]["final_growth_rate"] - 1) < MAP_AGREE for s in (2.0, 3.0)),
          "q21 grows at the final configuration's σ at scales 2 and 3")
    claim("solver.diverged_relative_deflection=inf" in data["run_overrides"], "the whole runs have no divergence stop")
    claim(stopped["scale"] == 3.0 and stopped["status"] == "diverged" and stopped["stop_time"] < 20.0
          and stopped["diverged_relative_deflection"] == 1.0,
          "at scale 3 a run with the default divergence stop (|tip deflection|/r = 1) stops as diverged")
    c3, c2, c1 = checks[3.0], checks[2.0], checks[1.0]
    r15, r2, r3 = runs[1.5], runs[2.0], runs[3.0]
    return fill("**What the map can say.** Exactly whether small perturbations grow about each frozen configuration "
                "held at rest — i.e. whether the arm can be held there — and the growth rate. Points are checked with "
                "the full nonlinear model (`perturbation_check`: held at the point, displaced along the least-stable "
                "eigenvector by {amp} mm for {tc} s; recorded {date} at commit {commit} by "
                "`benchmarks/stability_checks.py`, whose `--check` measures again): soft × 3 at r = {r} m has σ = "
                "{s3:.3f} 1/s and the simulation grows at {n3:.3f} 1/s; soft × 2, σ = {s2:.4f} vs {n2:.4f} simulated; "
                "soft itself neither grows nor decays (amplification {a1:.4f} in {tc} s). The full {tr} s runs of the "
                "soft scenario with the servo scaled (`solver.diverged_relative_deflection = inf`: at scale 3 the tip "
                "deflection reaches r at t = {ts:.2f} s, where a run with the default stops as diverged) agree: q21's "
                "peak per {w} s decays at scale 1.5 ({p15a:s2} → {p15b:s2} m), grows at {g2:.2g} 1/s at scale 2 "
                "({p2a:s2} → {p2b:s2} m; linear σ = {f2:.4f}) and at {g3:.2g} 1/s at scale 3 ({p3a:s2} → {p3b:s2} m; "
                "σ = {f3:.3f}) — the growth rate of the final configuration, where the run spends its time.",
                amp=f"{1e3 * c3['amplitude']:g}", tc=f"{c3['t_end']:g}", date=data["date"], commit=data["commit"],
                r=f"{final[0]:g}", s3=c3["linear_growth_rate"], n3=c3["nonlinear_growth_rate"],
                s2=c2["linear_growth_rate"], n2=c2["nonlinear_growth_rate"], a1=c1["amplification"],
                tr=f"{r3['t_end']:g}", ts=stopped["stop_time"], w=f"{r3['window']:g}", p15a=r15["peaks"][0],
                p15b=r15["peaks"][-1], g2=r2["growth_rate"], p2a=r2["peaks"][0], p2b=r2["peaks"][-1],
                f2=r2["final_growth_rate"], g3=r3["growth_rate"], p3a=r3["peaks"][0], p3b=r3["peaks"][-1],
                f3=r3["final_growth_rate"])


#: docs/stepping.md's agreement runs: the base case, 1 s in 1 ms steps, compared on the 10 ms output samples.
STEPPING = ["solver.t_end=1.0", "solver.output_step=0.01"]
STEPPING_DT = 1e-3
#: The tip difference (m) the text promises between a stepped run and flexarm run's (DOP853 at rtol 1e-8 on both,
#: with different step sequences: ~1e-11 m measured, a wrong held input or a lost event ~1e-4 m or more).
STEPPING_BOUND = 1e-9


def _stepped_tips(c: Context, overrides, inputs: str):
    """(tips of the whole run, tips of the stepped run) on the output samples, m; the caller's loop for
    ``inputs="efforts"`` runs flexarm's sampled servo (update at t_k, efforts held for the sample time)."""
    from ..runner import build_controller
    from ..scenarios import load_scenario
    from ..stepping import SimulatedArm

    config = load_scenario("base", list(overrides))
    whole = c.run(list(overrides), scenario="base")
    # the arm of STEPPING alone: a sample time in ``overrides`` is the caller's servo's, which an arm driven by
    # efforts does not read (given to it, it would say so: stepping.arm.EFFORTS_UNREAD)
    arm = SimulatedArm(load_scenario("base", list(STEPPING)), inputs=inputs)
    d, every = arm.dof, round(config.solver.output_step / STEPPING_DT)
    names = list(whole.metadata["coordinates"])
    Q = np.column_stack([whole[n] for n in names])
    servo = build_controller(config, arm.plant) if inputs == "efforts" else None
    z = None if servo is None else servo.initial_state()
    out = [arm.x[:d].copy()]
    for k in range(len(whole.t) * every - every):
        if servo is None:
            arm.step(None, STEPPING_DT)
        else:
            x, t = arm.x, k * STEPPING_DT
            z = servo.update(t, x[:d], x[d : 2 * d], z, arm.acceleration())
            arm.step(servo.output(t, x[:d], x[d : 2 * d], z), STEPPING_DT)
        if (k + 1) % every == 0:
            out.append(arm.x[:d].copy())
    return (np.array([arm.tip.position(q) for q in Q]), np.array([arm.tip.position(q) for q in out]),
            np.array([np.hypot(*arm.tip.deflection(q)) for q in Q]))


def stepping_agreement(c: Context) -> list:
    inside_whole, inside, deflection = _stepped_tips(c, STEPPING, "none")
    sampled = STEPPING + [f"controller.sample_time={STEPPING_DT!r}"]
    outside_whole, outside, _ = _stepped_tips(c, sampled, "efforts")
    claim(np.abs(inside - inside_whole).max() < STEPPING_BOUND,
          "stepped with the servo inside, the tip stays within 1e-9 m of flexarm run's")
    claim(np.abs(outside - outside_whole).max() < STEPPING_BOUND,
          "with the sampled servo outside, the tip stays within 1e-9 m of flexarm run's of the sampled servo")
    apart = np.abs(outside_whole - inside_whole).max()
    claim(apart > 1e3 * STEPPING_BOUND, "the sampled and the continuous servo are far apart compared with the bound")
    return fill("The `base` run (the report's servo, n = 2, gravity on) for 1 s in 1 ms steps, compared on `flexarm "
                "run`'s 10 ms samples: with the servo inside (`inputs=\"none\"`) the tip stays within 1e-9 m of "
                "`flexarm run`'s, while its deflection reaches {peak:.3g} mm; with flexarm's servo sampled at T = "
                "1 ms outside (the caller updates it at each step and holds its efforts for T, `inputs=\"efforts\"`) "
                "within 1e-9 m of `flexarm run` of the same sampled servo. The sampled and the continuous servo "
                "move the tip {apart:.3g} mm apart: a bound of 1e-9 m tells the two controller placements apart "
                "(`tests/test_stepping.py` checks every coordinate).", peak=1e3 * deflection.max(), apart=1e3 * apart)


#: docs/stepping.md's accuracy paragraph: the record's tolerance rows (rtol; atol = 3e-3·rtol) and its policies.
_STEPPING_TOLERANCES = {1e-5: "rtol=1e-05, atol=3e-08", 1e-6: "rtol=1e-06, atol=3e-09"}
_STEPPING_POLICIES = {"uniform random": ("Reach-v0, uniform random", "uniform random"),
                      "exploration": ("Reach-v0, exploration sigma 0.1", "exploration sigma 0.1"),
                      "task": ("Settle-v0, residual sigma 0.3", "Settle-v0: servo + residual sigma 0.3")}
#: The sensors the accuracy is judged against (docs/stepping.md): a linear encoder on r, m; a 20-bit angle encoder's
#: step at the tip of a 2 m arm, m (2π/2²⁰ rad × 2 m).
LINEAR_ENCODER_M = 1e-6
ANGLE_ENCODER_TIP_M = 2 * math.pi / 2**20 * 2.0


def stepping_accuracy(c: Context) -> list:
    """docs/stepping.md's accuracy and step counts, from the record of benchmarks/bench_stepping.py."""
    data = read_record("bench_stepping")
    acc, steps = data["accuracy"], data["kernel_steps"]
    claim(tuple(data["env_tolerance"]) == (1e-6, 3e-9), "the environments' default tolerance is rtol 1e-6, atol 3e-9")
    worst = {rtol: max(acc[policy][key]["error"] for policy, _ in _STEPPING_POLICIES.values())
             for rtol, key in _STEPPING_TOLERANCES.items()}
    claim(worst[1e-6] < 1e-7, "at the default the tip stays within 1e-7 m of the tight reference (the test's bound)")
    claim(worst[1e-6] < 0.1 * LINEAR_ENCODER_M, "the default's error is below a tenth of a linear encoder's step")
    claim(3 < worst[1e-5] / worst[1e-6] < 30, "a tenfold looser rtol gives about a tenfold error")
    default = {k: steps[f"adaptive: {name}"] for k, (_, name) in _STEPPING_POLICIES.items()}
    scenario = {k: steps[f"adaptive, tolerance=None: {name}"] for k, (_, name) in _STEPPING_POLICIES.items()}
    claim(all(default[k] < scenario[k] for k in default), "the default takes fewer steps than the scenario's tolerance")
    claim(default["uniform random"] > default["exploration"] > default["task"],
          "uniform random needs the most steps per control step, the task's policy the fewest")
    return fill("Each tenfold loosening of rtol adds about a tenfold error: at rtol = 1e-5 the tip strays up to "
                "{e5:.1e} m, {p5:.0f} % of a linear encoder's 1e-6 m; at 1e-6, the default, up to {e6:.1e} m, {p6:.1f} % "
                "of it and {a6:.2f} % of an angle encoder's step at the tip (20 bits on a 2 m arm: 1.2e-5 m; the root "
                "strain such a deflection corresponds to is far below a gauge's); `tests/test_stepping_records.py` "
                "checks that the record's default stays within 1e-7 m. The savings shrink as the tolerance loosens: "
                "the 1 ms control step caps a DOP853 step, so a control step takes {d0:.1f} of them under uniform "
                "random efforts at the default, {d1:.1f} under exploration noise and {d2:.1f} under a policy that does "
                "the task, against {s0:.1f}, {s1:.1f} and {s2:.1f} at the scenario's tolerance (the record's "
                "`DOP853/step` column, {date}).",
                e5=worst[1e-5], p5=100 * worst[1e-5] / LINEAR_ENCODER_M, e6=worst[1e-6],
                p6=100 * worst[1e-6] / LINEAR_ENCODER_M, a6=100 * worst[1e-6] / ANGLE_ENCODER_TIP_M,
                d0=default["uniform random"], d1=default["exploration"], d2=default["task"],
                s0=scenario["uniform random"], s1=scenario["exploration"], s2=scenario["task"], date=data["date"])


def _steps_per_second(us_per_step: float) -> float:
    """Steps per second of a step that costs ``us_per_step`` µs, to three significant digits (a measurement on a
    shared machine: the digits below are noise)."""
    return float(f"{1e6 / us_per_step:.3g}")


def stepping_speed(c: Context) -> list:
    """docs/stepping.md's steps per second of the environments, from the record of benchmarks/bench_stepping.py
    (CPU time; the single environment's policies, the tolerance and fixed-step options, the vector environment)."""
    data = read_record("bench_stepping")
    env, vector = data["env"], data["vector"]
    rate = {key: _steps_per_second(cpu) for key, (cpu, _) in env.items()}
    names = {"uniform": "uniform random", "explore": "exploration sigma 0.1", "rest": "at rest (zero actions)",
             "task": "Settle-v0: servo + residual sigma 0.3"}
    default = {k: rate[f"adaptive: {name}"] for k, name in names.items()}
    scenario = rate["adaptive, tolerance=None: uniform random"]
    fixed = rate["fixed_substeps=1: uniform random"]
    reacher = _steps_per_second(data["reacher"][0])
    arms = _steps_per_second(vector["adaptive"][0])
    ratio = env["adaptive: uniform random"][0] / vector["adaptive"][0]
    threads = data["vector_variants"]["threads=2"]
    claim(default["uniform"] < default["explore"] < default["task"] < default["rest"],
          "uniform random is the slowest policy, the arm at rest the fastest")
    claim(scenario < default["uniform"] < fixed, "under uniform random: the scenario's tolerance slowest, fixed fastest")
    claim(1 < ratio < 10, "the vector environment steps more arms per CPU second than the single one, short of 10x")
    claim(threads[0] > vector["adaptive"][0], "threads=2 never cuts the CPU time of a vector step")
    lanes_off = env["adaptive: uniform random"][0] / data["vector_variants"]["lanes=False"][0]
    claim(0.67 < lanes_off < 1.5, "without the lanes the vector environment is about as fast as single environments")
    return fill("Recorded {date} (`benchmarks/records/bench_stepping.md`, commit {commit}: {machine}, load average "
                "{load}, CPU time, one measurement on a shared machine): `flexarm/Reach-v0` at the default tolerance "
                "takes {u:.0f} steps/s under uniform random actions, {e:.0f} under exploration noise and {r:.0f} at "
                "rest, `flexarm/Settle-v0` {t:.0f} under its task's policy; Gymnasium's MuJoCo `Reacher-v5`, made "
                "the same way (its control step {rdt:g} ms), {m:.0f} under uniform random actions. Under uniform random actions the scenario's "
                "tolerance (`tolerance=None`) takes {n:.0f} steps/s and `fixed_substeps=1` {f:.0f}. The vector "
                "environment of {arms} arms takes {v:.0f} arm steps/s under uniform random actions, {x:.1f} times "
                "the single environment, short of its goal of ten times.",
                date=data["date"], commit=data["commit"], machine=data["machine"], load=f"{data['load']:g}",
                u=default["uniform"], e=default["explore"], r=default["rest"], t=default["task"], m=reacher,
                n=scenario, f=fixed, arms=str(data["arms"]), v=arms, x=ratio, rdt=1e3 * float(data["reacher_dt"]))


def stepping_vector_options(c: Context) -> list:
    """docs/stepping.md's ``lanes`` and ``threads`` of the vector environment: what each costs or gains, per arm
    step under uniform random actions, from the record of benchmarks/bench_stepping.py (CPU and wall time)."""
    data = read_record("bench_stepping")
    single = data["env"]["adaptive: uniform random"]
    lanes, variants = data["vector"]["adaptive"], data["vector_variants"]
    off, threads = variants["lanes=False"], variants["threads=2"]
    claim(single[0] / lanes[0] > 1, "the lanes step more arms per CPU second than the single environment")
    claim(0.67 < single[0] / off[0] < 1.5, "without the lanes the vector environment is about as fast as single ones")
    claim(threads[0] > lanes[0], "threads=2 never cuts the CPU time of a vector step")
    shorter = threads[1] < lanes[1]
    return fill("Recorded {date} (`benchmarks/records/bench_stepping.md`, {machine}, load average {load}; {arms} "
                "arms of `flexarm/Reach-v0` under uniform random actions, arm steps per second): `lanes=True`, the "
                "default, {v:.0f} of CPU, {x:.1f} times the single environment; `lanes=False` {o:.0f}, {ox:.2f} times "
                "it; `threads=2` {tc:.0f} of CPU and {tw:.0f} of wall, against one thread's {vw:.0f} of wall: "
                + ("more CPU for a shorter wall time." if shorter else
                   "more CPU, and no shorter wall time on this shared machine."),
                date=data["date"], machine=data["machine"], load=f"{data['load']:g}", arms=str(data["arms"]),
                v=_steps_per_second(lanes[0]), x=single[0] / lanes[0], o=_steps_per_second(off[0]),
                ox=single[0] / off[0], tc=_steps_per_second(threads[0]), tw=_steps_per_second(threads[1]),
                vw=_steps_per_second(lanes[1]))


#: Block name -> function(Context) -> segments.
BLOCKS = {
    "readme-compare": readme_compare,
    "strain-gains": strain_gains,
    "shaper-sensitivity": shaper_sensitivity,
    "shaper-fast": shaper_fast,
    "lqr-fast": lqr_fast,
    "lqg-encoders": lqg_encoders,
    "anti-windup": anti_windup,
    "compare-fast-intro": compare_intro,
    "compare-fast-nominal": compare_nominal,
    "compare-fast-worst": compare_worst,
    "compare-fast-arms": compare_arms,
    "compare-fast-verdicts": compare_verdicts,
    "compare-fast-overshoot": compare_overshoot,
    "analysis-frequencies": analysis_frequencies,
    "analysis-soft-boundary": analysis_soft_boundary,
    "analysis-map-checks": analysis_map_checks,
    "analysis-transient-growth": analysis_transient_growth,
    "identification-sampling": identification_sampling,
    "errata-findings-intro": errata_findings_intro,
    "errata-findings-phi": errata_findings_phi,
    "errata-findings-q12": errata_findings_q12,
    "errata-findings-soft": errata_findings_soft,
    "errata-findings-fast": errata_findings_fast,
    "errata-modal-integrals": errata_modal_integrals,
    "errata-breakaway-gains": errata_breakaway_gains,
    "errata-settling-times": errata_settling_times,
    "errata-inertia-gain": errata_inertia_gain,
    "errata-fast-gains": errata_fast_gains,
    "errata-two-mass": errata_two_mass,
    "errata-soft-modes": errata_soft_modes,
    "errata-physical-base": errata_physical_base,
    "model-physical-windup": model_physical_windup,
    "model-spin-diverged": model_spin,
    "model-base-geometry": model_base_geometry,
    "model-ei1": model_ei1,
    "model-behind-pivot": model_behind_pivot,
    "model-case1-changes": model_case1_changes,
    "strain-half-depth": strain_half_depth,
    "controllers-speed": controllers_speed,
    "stepping-accuracy": stepping_accuracy,
    "stepping-speed": stepping_speed,
    "stepping-vector-options": stepping_vector_options,
    "stepping-agreement": stepping_agreement,
    "sweeps-tradeoff": sweeps_tradeoff,
}


# --------------------------------------------------------------------------- command line

def _checkout_of(folder: Path) -> Path | None:
    """The flexarm source checkout ``folder`` is in (a folder with pyproject.toml and src/flexarm/), or None."""
    for candidate in (folder, *folder.parents):
        if (candidate / "pyproject.toml").is_file() and (candidate / "src" / "flexarm" / "__init__.py").is_file():
            return candidate.resolve()
    return None


def checkout_mismatch(cwd: Path, module: str = "flexarm.reporting.doc_numbers") -> str:
    """Why this module must not rewrite (or check) the docs when run from ``cwd``, or ``""``.

    It works on the documents of the checkout it is imported from (:data:`ROOT`).  Run from another checkout
    (flexarm installed from elsewhere, e.g. an editable install of a second clone), it would silently rewrite
    that other tree's docs; installed from a wheel, there are no docs beside it.  The fix is the same:
    ``PYTHONPATH=src`` from the checkout's root (the message names ``module``, the one to run so).
    """
    here = _checkout_of(cwd.resolve())
    fix = f"run `PYTHONPATH=src python3 -m {module}` from the checkout's root"
    if not (ROOT / "docs").is_dir() or _checkout_of(ROOT) != ROOT.resolve():
        return f"flexarm is imported from {Path(__file__).resolve().parents[1]}, not from a source checkout with docs/; {fix}"
    if here is not None and here != ROOT.resolve():
        return (f"flexarm is imported from {ROOT / 'src'}, not from this checkout ({here}): this would rewrite the "
                f"docs of {ROOT}; {fix}")
    return ""


def main(argv=None) -> int:
    """``python3 -m flexarm.reporting.doc_numbers [--write | --check] [--only NAME ...] [--workdir DIR]``."""
    parser = argparse.ArgumentParser(prog="python3 -m flexarm.reporting.doc_numbers",
                                     description="regenerate (--write) or check (--check) the numbers the docs quote")
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--write", action="store_true", help="rewrite every generated block in place")
    mode.add_argument("--check", action="store_true", help="report stale blocks (exit 1 if any); the default")
    parser.add_argument("--only", nargs="+", default=None, metavar="NAME", help="only these blocks")
    parser.add_argument("--workdir", type=Path, default=None,
                        help="folder for the comparison's sweep records (reused by a second call)")
    args = parser.parse_args(argv)
    wrong_tree = checkout_mismatch(Path.cwd())
    if wrong_tree:
        print(f"{parser.prog}: {wrong_tree}", file=sys.stderr)
        return 2
    unknown = sorted(set(args.only or ()) - set(BLOCKS))
    if unknown:  # a misspelt name would otherwise check nothing and report success
        print(f"{parser.prog}: --only {', '.join(unknown)}: no such generated block (known: {', '.join(sorted(BLOCKS))})",
              file=sys.stderr)
        return 2
    context = Context(args.workdir)
    problems = []
    for doc in DOCUMENTS:
        path = ROOT / doc
        text = path.read_text(encoding="utf-8")
        if args.write:
            new = write_text(text, context, args.only)
            if new != text:
                from ..fileio import atomic_write_text

                atomic_write_text(path, new)
                print(f"rewrote {doc}")
        else:
            problems += [f"{doc}: {p}" for p in check_text(text, context, args.only)]
    for p in problems:
        print(p)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
