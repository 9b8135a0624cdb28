"""Open-loop replay of a friction screw's own logged efforts: how closely it reproduces the run, against the log's
sample interval; prints one table, no pass/fail.

    PYTHONPATH=src python3 benchmarks/friction_replay.py            # ~1-2 min of CPU
    ... --record    # and write the table, dated, into docs/identification.md's recorded block

Each case is the base arm with its r axis on ``drive = "leadscrew_friction"`` (θ and φ held at 0), run by the
scenario's servo to r = 1.01 m or 1.2 m; its efforts (F_c, T_c_theta, T_c_phi, as the controller applied them)
are logged every h and replayed open loop through ``controller.type = "open-loop"`` with a cubic through the
samples (what ``flexarm identify`` does with ``input = "efforts"``), from the same initial state, at the run's
tolerance and at a tighter one; the table gives the largest and rms difference of r from the run itself over
the record, and the number of friction events of each.  For
comparison the same move without friction (μ = 0 on the same drive: its branches switch, the force does not
change) and on the report's ideal screw (``drive = "leadscrew"``).  docs/identification.md ("Friction and
open-loop replay") reads it.
"""

from __future__ import annotations

import argparse
import datetime
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

#: (label, friction μ, drive, reference r in m, record length in s)
CASES = [
    ("self-locking screw, μ = 0.3, r → 1.01 m", 0.3, "leadscrew_friction", 1.01, 1.0),
    ("self-locking screw, μ = 0.3, r → 1.01 m", 0.3, "leadscrew_friction", 1.01, 2.0),
    ("self-locking screw, μ = 0.3, r → 1.2 m", 0.3, "leadscrew_friction", 1.2, 2.0),
    ("friction screw at μ = 0, r → 1.01 m", 0.0, "leadscrew_friction", 1.01, 1.0),
    ("the report's ideal screw, r → 1.01 m", 0.3, "leadscrew", 1.01, 1.0),
]
#: Log intervals, s.
STEPS = (0.002, 0.001, 0.0005, 0.0002)
#: The replay again at a tighter tolerance than the run's (rtol 1e-8, atol 3e-11): what the integration adds.
TIGHT = ["solver.rtol=1e-10", "solver.atol=1e-12"]


def replay(mu: float, drive: str, ref: float, t_end: float, step: float, folder: Path) -> dict:
    """The run and its open-loop replay from its own efforts logged every ``step`` s."""
    from flexarm.parameters import apply_overrides
    from flexarm.references.efforts import write_effort_table
    from flexarm.runner import run
    from flexarm.scenarios import load_scenario

    efforts = ("F_c", "T_c_theta", "T_c_phi")
    truth = load_scenario("base", [f"solver.t_end={t_end!r}", f"solver.output_step={step!r}", f"axes.r.drive={drive}",
                                   f"axes.r.friction={mu!r}", f"reference.r={ref!r}", "reference.theta=0",
                                   "reference.phi=0"])
    result = run(truth)
    t = np.asarray(result.t)
    table = folder / "efforts.csv"
    write_effort_table(table, t, {u: np.asarray(result[u]) for u in efforts}, efforts)
    out = {"events": len(result.events or [])}
    for key, tolerance in (("", []), ("_tight", TIGHT)):
        config = apply_overrides(truth, ["controller.type=open-loop", f"feedforward.table={str(table)!r}",
                                         "feedforward.interpolation=cubic", f"solver.t_end={t_end + 0.5 * step!r}",
                                         *tolerance])
        replayed = run(config)
        d = np.asarray(replayed["r"])[: t.size] - np.asarray(result["r"])
        out.update({f"max{key}": float(np.max(np.abs(d))), f"rms{key}": float(np.sqrt(np.mean(d**2))),
                    f"events_replay{key}": len(replayed.events or [])})
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--record", action="store_true", help="write the table into docs/identification.md")
    args = ap.parse_args()
    lines = [f"friction replay, {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC "
             "(benchmarks/friction_replay.py)", "",
             "| case | record, s | log interval, ms | max \\|r replayed − r\\|, µm | rms, µm | events: run / replay "
             "| the replay at rtol 1e-10: max, µm | rms, µm | events |",
             "|---|---|---|---|---|---|---|---|---|"]
    c0 = time.process_time()
    with tempfile.TemporaryDirectory() as tmp:
        for label, mu, drive, ref, t_end in CASES:
            for step in STEPS:
                out = replay(mu, drive, ref, t_end, step, Path(tmp))
                lines.append(f"| {label} | {t_end:g} | {1e3 * step:g} | {1e6 * out['max']:.3g} | "
                             f"{1e6 * out['rms']:.3g} | {out['events']} / {out['events_replay']} | "
                             f"{1e6 * out['max_tight']:.3g} | {1e6 * out['rms_tight']:.3g} | "
                             f"{out['events_replay_tight']} |")
                print(lines[-1], flush=True)
    lines.append("")
    lines.append(f"({time.process_time() - c0:.0f} s CPU)")
    text = "\n".join(lines)
    print(text)
    if args.record:
        from flexarm.fileio import atomic_write_text

        doc = Path(__file__).resolve().parent.parent / "docs" / "identification.md"
        page = doc.read_text(encoding="utf-8")
        begin = ("<!-- begin recorded friction-replay (PYTHONPATH=src python3 benchmarks/friction_replay.py "
                 "--record) -->\n")
        end = "<!-- end recorded friction-replay -->"
        i, j = page.index(begin) + len(begin), page.index(end)
        atomic_write_text(doc, page[:i] + text + "\n" + page[j:])
        print(f"recorded in {doc}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
