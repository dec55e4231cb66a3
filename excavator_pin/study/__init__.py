"""Design studies: many machine variants × tasks on Dask, and the optimal synthesis of drives.

May import: :mod:`excavator_pin.model`, :mod:`excavator_pin.cycle`,
:mod:`excavator_pin.workspace`, :mod:`excavator_pin.drives`, :mod:`excavator_pin.energy`, and
the top-level pipelines :mod:`excavator_pin.simulation` and :mod:`excavator_pin.compare`.
Nothing but the command line imports it.

The study file and its sampling: :mod:`.spec`, :mod:`.parameters`; one variant × task:
:mod:`.evaluate`; the Dask runner and its cache: :mod:`.run`; the files and the figures:
:mod:`.save`, :mod:`.analysis`, :mod:`.figures`; the optimisation (pymoo): :mod:`.optimization`.
Only :func:`study` is imported with the package (pandas, Dask and matplotlib load when used).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .run import StudyRun
    from .spec import Study

__all__ = ["study"]


def study(
    path: str | Path | Study,
    out: str | Path | None = None,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    cache: str | Path | None = None,
    progress: bool | None = None,
    figures: bool = True,
    connect_timeout: float = 10.0,
) -> StudyRun:
    """Run a study file (``studies/*.toml``) on Dask and, given ``out``, write results.parquet,
    summary.json and figures/ there.

    ``workers``: 0 runs in this process, N a ``distributed.LocalCluster`` of N worker processes
    with one thread each, on 127.0.0.1 (default: one per core); ``scheduler``: the address of
    a running Dask scheduler instead (one you trust: Dask's protocol carries pickles),
    reached within ``connect_timeout`` seconds; ``cache``: the folder where each finished
    variant × task is kept (default ``<out>/.study-cache``; none without ``out``), so a rerun
    computes only what is missing. Returns a :class:`~excavator_pin.study.run.StudyRun`; its
    ``table`` is results.parquet (one row per variant × task, ``status`` and ``message`` last).
    """
    from .save import study as _study

    return _study(
        path,
        out,
        workers=workers,
        scheduler=scheduler,
        cache=cache,
        progress=progress,
        figures=figures,
        connect_timeout=connect_timeout,
    )
