"""Benchmark: a design study's cost per variant, and what Dask adds, measured side by side.

In one run, on the variants of ``studies/boom_arm.toml`` (its outputs: the cycle at 200 Hz, a
41³ sweep with a 1080 kg payload, ISO 6015 on a 25 × 25 × 65 grid, the lift chart at two
points, the ISO 7135 working range; no figures):

- one variant × task, in this process: CPU time of each part (machine written and loaded,
  cycle with drives, sweep, ISO 6015 bucket and arm, lift, working range) and in all;
- the same J jobs run serially in this process (the work), on a ``LocalCluster`` of 1 worker
  and of 2 workers (each started and warmed up before the clock starts: the workers' imports
  are not the study's work): wall clock of each, the 2-worker speed-up over 1 worker, and
  Dask's overhead = (1-worker wall − serial wall) / serial wall (scheduling, serialisation,
  the results' trips back), and the same in CPU time (the workers' and this process's, which
  hosts the scheduler), against the serial CPU time.

Run: ``.venv/bin/python benchmarks/bench_study.py [JOBS]`` (default 24). The machine's other
load shows in the wall clocks: the load average is printed beside them.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))


def parts(job) -> dict[str, float]:
    """CPU seconds of each part of one job (the same calls as ``evaluate``)."""
    from excavator_pin.cycle.task_file import parse_task
    from excavator_pin.drives.sidecar import hydraulics_from_mapping
    from excavator_pin.model.loader import load
    from excavator_pin.model.working_range import envelope
    from excavator_pin.ratings.iso6015 import iso6015
    from excavator_pin.ratings.iso10567 import lift_capacity
    from excavator_pin.simulation import simulate_with_drives
    from excavator_pin.study.evaluate import machine_files
    from excavator_pin.workspace.sweep import sweep

    out = {}
    clock = time.process_time
    t = clock()
    urdf, sidecar, name = machine_files(job.base, job.params)
    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / f"{name}.urdf"
        p.write_text(urdf)
        exc = load(p)
        hyd = hydraulics_from_mapping(exc, sidecar)
        out["machine written and loaded"] = clock() - t
        t = clock()
        simulate_with_drives(exc, parse_task(job.task), hydraulics=hyd)
        out["cycle at 200 Hz with drives"] = clock() - t
        t = clock()
        sw = job.outputs["sweep"]
        sweep(exc, resolution=sw["resolution"], payload=sw["payload_kg"], keep_poses=False)
        out["sweep 41³ with payload"] = clock() - t
        t = clock()
        for kind in ("bucket", "arm"):
            iso6015(exc, hyd, kind, grid=tuple(job.outputs["iso6015"]["grid"]))
        out["ISO 6015 bucket and arm"] = clock() - t
        t = clock()
        for r, h in job.outputs["lift"]["points"].values():
            lift_capacity(exc, hyd, [r], [h])
        out["lift capacity (2 points)"] = clock() - t
        t = clock()
        envelope(exc)
        out["working range (cached by the sweep)"] = clock() - t
    return out


def _cpu() -> float:
    t = os.times()
    return t.user + t.system


def timed_cluster(todo, n: int) -> tuple[float, float]:
    """(wall clock [s], CPU time of the workers and this process [s]) of ``todo`` on the
    LocalCluster of n workers a study starts (:func:`excavator_pin.study.run._cluster`)."""
    from excavator_pin.study.evaluate import evaluate
    from excavator_pin.study.run import _cluster, _on_dask

    client, cluster = _cluster(n, None)
    try:
        client.gather(client.map(evaluate, todo[:n], pure=False))  # warm up: imports, caches
        rows = []

        class Bar:
            def update(self):
                pass

        w0, m0 = sum(client.run(_cpu).values()), _cpu()
        t = time.perf_counter()
        _on_dask(client, todo, lambda job, row: rows.append(row), Bar())
        wall = time.perf_counter() - t
        w1, m1 = sum(client.run(_cpu).values()), _cpu()
        print(f"  ({n} worker(s): workers {w1 - w0:.2f} s CPU, this process {m1 - m0:.2f} s)")
        return wall, w1 - w0 + m1 - m0
    finally:
        client.close()
        cluster.close()


def main(n_jobs: int = 24) -> None:
    from excavator_pin.study.evaluate import evaluate
    from excavator_pin.study.run import jobs
    from excavator_pin.study.spec import load_study

    study = load_study(REPO / "studies" / "boom_arm.toml")
    ok = []
    for j in jobs(study):  # the first reachable variants, default cycle
        if j.task_index == 0 and evaluate(j)["status"] == "ok":
            ok.append(j)
            if len(ok) == n_jobs + 2:
                break
    todo = ok[2:]
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    p = parts(ok[0])
    p = parts(ok[1])  # the second: no first-call costs
    print("\none variant x task, CPU time of one core [s]:")
    for k, v in p.items():
        print(f"  {k:<30} {v:7.3f}")
    print(f"  {'total':<30} {sum(p.values()):7.3f}   (target <= 1 s)")
    t = time.perf_counter()
    c = time.process_time()
    for j in todo:
        evaluate(j)
    serial, cpu = time.perf_counter() - t, time.process_time() - c
    print(
        f"\n{len(todo)} jobs, serial in this process: {serial:6.2f} s wall, {cpu:6.2f} s CPU "
        f"({cpu / len(todo):.3f} s a job)"
    )
    (one, cpu1), (two, cpu2) = timed_cluster(todo, 1), timed_cluster(todo, 2)
    for n, w, c in ((1, one, cpu1), (2, two, cpu2)):
        print(
            f"LocalCluster, {n} worker(s): {w:6.2f} s wall, {c:6.2f} s CPU (cluster + this process)"
        )
    print(f"(load average now {os.getloadavg()[0]:.2f}: other processes share the cores)")
    print(f"\n2 workers / 1 worker speed-up (wall): {one / two:.2f}x   (target >= 1.7x)")
    print(f"Dask overhead, wall (1 worker vs serial): {100 * (one - serial) / serial:+.1f} %")
    print(
        f"Dask overhead, CPU: (cluster CPU - serial CPU) / serial CPU = 1 worker "
        f"{100 * (cpu1 - cpu) / cpu:+.1f} %, 2 workers {100 * (cpu2 - cpu) / cpu:+.1f} %"
        "   (target < 5 %)"
    )


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 24)
