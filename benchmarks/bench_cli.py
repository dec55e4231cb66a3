"""Benchmark: the split of ``excavator-pin simulate`` on the default cycle, measured side by side.

In one run, best of several repetitions each:

- imports: a fresh interpreter importing the command line and building its parser (what every
  command pays before it starts), beside a bare interpreter start; "eager" adds what the old
  top-level import loaded for every command (pandas, matplotlib, meshcat);
- ``run_cycle()``: loading the model and the task, the cycle pipeline's stages (the
  simulation, the drives, the limits; :func:`~excavator_pin.pipeline.run_cycle`), and the
  cycle.csv table;
- CSV: cycle.csv written by the old pandas writer (``to_csv(float_format="%.10g")``, 10
  digits) and by the new one (:func:`~excavator_pin.pipeline.csvfile.write_csv`, every digit);
- figures: the seven figures drawn one after the other
  (:func:`~excavator_pin.pipeline.save.cycle_figures`), and the files and figures as the
  command writes them (:func:`~excavator_pin.pipeline.write`: the drive figures and figure 2b
  in a forked child while this process writes the files and draws figure 2 a, c, d);
- total: the whole command, ``python -m excavator_pin simulate --out DIR``, wall clock and
  the CPU time (user + system) it used; the machine's load shows in the wall clock only;
  beside it the bare API call in a fresh interpreter (``import excavator_pin as ep;
  ep.simulate(ep.load())``) and the ratio of the two (issue 19 asks for at most 2).

Run: ``.venv/bin/python benchmarks/bench_cli.py [REPEAT]``.
"""

from __future__ import annotations

import csv
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
ENV = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))


def best(fn, repeat: int) -> float:
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return min(out)


def _python(code: str) -> float:
    """Seconds a fresh interpreter reports for ``code`` (it prints them)."""
    res = subprocess.run(
        [sys.executable, "-c", code], env=ENV, capture_output=True, text=True, check=True
    )
    return float(res.stdout.split()[-1])


def _command(out: Path) -> tuple[float, float]:
    """Wall clock and CPU seconds (user + system) of the whole command."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "excavator_pin", "simulate", "--out", str(out)],
        env=ENV,
        capture_output=True,
        check=True,
    )
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def main(repeat: int = 5) -> None:
    start_wall = best(
        lambda: subprocess.run([sys.executable, "-c", "pass"], env=ENV, check=True), repeat
    )
    imports = min(
        _python(
            "import time; t = time.perf_counter(); from excavator_pin.cli import build_parser; "
            "build_parser(); print(time.perf_counter() - t)"
        )
        for _ in range(repeat)
    )
    # before: the top level imported every subpackage, and with them pandas, matplotlib and
    # meshcat, whatever the command
    imports_old = min(
        _python(
            "import time; t = time.perf_counter(); from excavator_pin.cli import build_parser; "
            "build_parser(); import pandas, matplotlib.figure, excavator_pin.viewer.scene, "
            "excavator_pin.ratings.figures, excavator_pin.workspace.figures; "
            "print(time.perf_counter() - t)"
        )
        for _ in range(repeat)
    )

    import numpy as np

    from excavator_pin.model.loader import load
    from excavator_pin.pipeline import run_cycle, write
    from excavator_pin.pipeline.csvfile import write_csv
    from excavator_pin.pipeline.save import cycle_figures

    state = {}

    def run_simulate():  # the pipeline's stages: task, cycle, drives, limits (no figures)
        state["run"] = run_cycle(load())

    t_sim = best(run_simulate, repeat)
    run = state["run"]
    result = run.result

    def run_table():
        state["table"] = result.to_dataframe()

    t_drives = best(run_table, repeat)
    table = state["table"]
    tmp = Path(tempfile.mkdtemp(prefix="bench_cli-"))
    t_csv_old = best(
        lambda: table.to_csv(tmp / "old.csv", index=False, float_format="%.10g"), repeat
    )
    columns = {c: table[c].to_numpy() for c in table.columns}
    t_csv_new = best(lambda: write_csv(tmp / "new.csv", columns), repeat)
    with open(tmp / "new.csv", newline="") as f:
        back = np.array(
            [[float(x) if x else np.nan for x in row] for row in list(csv.reader(f))[1:]]
        )
    exact = np.array_equal(back, table.to_numpy(), equal_nan=True)

    def figures_serial():  # every figure in this process, one after the other
        cycle_figures(run, tmp / "serial")

    def figures_background():  # pipeline.write: the command's split, with the files
        write(run, tmp / "bg")

    figures_serial()  # warm: fonts, caches, the characters of figure 2b
    t_fig_serial = best(figures_serial, max(2, repeat // 2))
    t_fig_bg = best(figures_background, max(2, repeat // 2))
    bare = min(
        _python(
            "import time; t = time.perf_counter(); import excavator_pin as ep; "
            "ep.simulate(ep.load()); print(time.perf_counter() - t)"
        )
        for _ in range(repeat)
    )

    runs = [_command(tmp / "command") for _ in range(repeat)]
    wall, cpu = min(r[0] for r in runs), min(r[1] for r in runs)
    old_sum = start_wall + imports_old + t_sim + t_drives + t_csv_old + t_fig_serial
    new_sum = start_wall + imports + t_sim + t_drives + t_csv_new + t_fig_bg

    print(
        f"excavator-pin simulate, default cycle ({len(result.t)} samples, "
        f"{len(columns)} columns), best of {repeat}, {os.cpu_count()} CPUs, "
        f"load average {os.getloadavg()[0]:.1f}"
    )
    rows = [
        ("interpreter start", start_wall, start_wall),
        ("imports + parser: eager | lazy", imports_old, imports),
        ("run_cycle(): cycle, drives, limits", t_sim, t_sim),
        ("cycle table", t_drives, t_drives),
        ("cycle.csv: pandas %.10g | write_csv", t_csv_old, t_csv_new),
        ("figures: serial | pipeline.write", t_fig_serial, t_fig_bg),
    ]
    print(f"{'':<38}{'old [s]':>9}{'share':>8}{'new [s]':>10}{'share':>8}{'new/old':>9}")
    for name, old, new in rows:
        print(
            f"{name:<38}{old:9.3f}{old / old_sum:8.1%}{new:10.3f}{new / new_sum:8.1%}"
            f"{new / old:9.2f}"
        )
    print(
        f"{'sum of the parts':<38}{old_sum:9.3f}{'':8}{new_sum:10.3f}{'':8}{new_sum / old_sum:9.2f}"
    )
    print(f"the whole command (new): {wall:.3f} s wall clock, {cpu:.3f} s CPU")
    print(
        f"the bare API call in a fresh interpreter (import excavator_pin; ep.simulate(ep.load()))"
        f": {bare:.3f} s; the command is {wall / bare:.2f} × that"
    )
    print(f"write_csv reads back bit for bit: {exact}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 5)
