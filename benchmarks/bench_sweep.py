"""Benchmark of the space-static sweep, measured side by side in one run (median of repeats).

Prints poses/s of
  1. ``excavator_pin.sweep()`` with a payload and a bucket digging force (streaming reductions,
     maps and envelope included), without and with the per-pose arrays kept;
  2. raw ``pin.rneaInParallel`` gravity-only on the same poses, with ``ModelPool(model, n)``
     and n = 1 and 2 threads (only the call itself is timed: q, v, a, tau preallocated);
  3. a plain Python loop of ``pin.computeStaticTorque`` with the same loads (f_ext per pose);
the ratios between them, and the peak RSS of a 10-million-pose ``--no-poses`` CLI sweep run in a
subprocess (``resource.getrusage(RUSAGE_CHILDREN)``).

    .venv/bin/python benchmarks/bench_sweep.py [--resolution 101] [--repeats 5]
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np
import pinocchio as pin

import excavator_pin as ep
from excavator_pin.workspace.grid import Grid
from excavator_pin.workspace.loads import DiggingForce
from excavator_pin.workspace.statics import static_moments_loop
from excavator_pin.workspace.sweep import sweep

PAYLOAD = 1000.0  # kg, about a heaped 0.6 m³ bucket of soil
TIP_LOAD = DiggingForce("bucket", 80e3)  # N


def median_time(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def time_rnea(exc, grid: Grid, threads: int, repeats: int) -> float:
    """Median time [s] of one ``rneaInParallel`` gravity-only call over the grid's poses."""
    model, n = exc.model, grid.size
    q = np.asfortranarray(exc.configuration(grid.angles(np.arange(n))).T)
    zeros = np.zeros((model.nv, n), order="F")
    tau = np.zeros((model.nv, n), order="F")
    pool = pin.ModelPool(model, threads)
    pin.rneaInParallel(threads, pool, q[:, :1000], zeros[:, :1000], zeros[:, :1000], tau[:, :1000])
    return median_time(lambda: pin.rneaInParallel(threads, pool, q, zeros, zeros, tau), repeats)


def peak_rss_of_cli_sweep(poses: int) -> tuple[float, float, int]:
    """(peak RSS [MiB], wall time [s], exit code) of a ``--no-poses`` sweep in a subprocess."""
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [
            sys.executable,
            "-m",
            "excavator_pin",
            "sweep",
            "--poses",
            str(poses),
            "--payload",
            str(PAYLOAD),
            "--tip-force",
            f"bucket:{TIP_LOAD.force:g}",
            "--no-poses",
            "--out",
            os.path.join(tmp, "sweep"),
        ]
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        wall = time.perf_counter() - t0
        if proc.returncode:
            print(proc.stderr, file=sys.stderr)
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_maxrss / 1024.0, wall, proc.returncode  # Linux: ru_maxrss in KiB


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--resolution", type=int, default=101, help="values per pitch joint")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--loop-poses", type=int, default=20_000)
    parser.add_argument("--rss-poses", type=int, default=10_000_000)
    parser.add_argument("--skip-rss", action="store_true")
    args = parser.parse_args(argv)

    if not args.skip_rss:  # first, while this process is small: the child starts as its
        rss, wall, code = peak_rss_of_cli_sweep(args.rss_poses)  # copy (fork/vfork)
        own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    exc = ep.load()
    grid = Grid.from_resolution(exc, args.resolution)
    n = grid.size
    affinity = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None
    print(
        f"cores: os.cpu_count() = {os.cpu_count()}, usable = {affinity}; "
        f"Pinocchio {pin.__version__}, numpy {np.__version__}"
    )
    print(
        f"poses: {n:,} ({args.resolution}³ at swing 0), loads: payload {PAYLOAD:g} kg + "
        f"bucket digging force {TIP_LOAD.force / 1e3:g} kN; median of {args.repeats}\n"
    )

    sweep(exc, Grid.from_resolution(exc, 9), payload=PAYLOAD, tip_load=TIP_LOAD)  # warm up
    t_stream = median_time(
        lambda: sweep(exc, grid, payload=PAYLOAD, tip_load=TIP_LOAD, keep_poses=False), args.repeats
    )
    t_keep = median_time(
        lambda: sweep(exc, grid, payload=PAYLOAD, tip_load=TIP_LOAD, keep_poses=True),
        max(1, args.repeats // 2),
    )

    rnea = {threads: time_rnea(exc, grid, threads, args.repeats) for threads in (1, 2)}

    rng = np.random.default_rng(0)
    subset = grid.angles(rng.choice(n, size=min(args.loop_poses, n), replace=False))
    t_loop = median_time(
        lambda: static_moments_loop(exc, subset, payload=PAYLOAD, tip_load=TIP_LOAD), 3
    )

    rate = {
        "sweep() streaming (--no-poses)": n / t_stream,
        "sweep() keeping per-pose arrays": n / t_keep,
        "rneaInParallel gravity-only, 1 thread": n / rnea[1],
        "rneaInParallel gravity-only, 2 threads": n / rnea[2],
        "computeStaticTorque loop, same loads": len(subset) / t_loop,
    }
    width = max(map(len, rate))
    for name, r in rate.items():
        print(f"  {name:<{width}}  {r / 1e6:8.3f} M poses/s")
    base = rate["rneaInParallel gravity-only, 2 threads"]
    loop = rate["computeStaticTorque loop, same loads"]
    print()
    for name in ("sweep() streaming (--no-poses)", "sweep() keeping per-pose arrays"):
        print(
            f"  {name:<{width}}  {rate[name] / base:6.2f}× raw rneaInParallel (2 threads)"
            f"   {rate[name] / loop:7.1f}× the plain loop"
        )
    if not args.skip_rss:
        status = "ok" if code == 0 else f"FAILED (exit {code})"
        print(
            f"\n  CLI sweep --poses {args.rss_poses:,} --no-poses: peak RSS {rss:,.0f} MiB "
            f"(the benchmark process itself was {own:,.0f} MiB when it started it), wall "
            f"{wall:.1f} s ({args.rss_poses / wall / 1e6:.2f} M poses/s including start-up, "
            f"envelope and figures), {status}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
