"""The study cache: one ``<job key>.json`` per finished variant × task, written by an atomic
rename (:func:`write_row`) and read back only when it is a row of that job (:func:`read_row`).

The cache is a folder anyone may have written into, so nothing in it is trusted: a file that is
too large, not JSON, nested deeper than a row, or JSON of another shape (a list, a string, a
table where a number belongs, another job's key, a status :func:`~.evaluate.evaluate` never
gives) is not used: its row is computed again, with a :class:`~excavator_pin.errors.StudyWarning`
saying which file and why.
"""

from __future__ import annotations

import json
import os
import warnings
from pathlib import Path

from ..errors import StudyWarning
from .evaluate import Job

__all__ = ["MAX_ROW_BYTES", "MAX_TEXT", "STATUSES", "read_row", "write_row"]

#: the statuses a cached row may have (a ``lost`` row is never cached)
STATUSES = ("ok", "unreachable", "invalid", "failed")
#: largest cache file read [bytes]: a row has some hundred numbers, a few kB
MAX_ROW_BYTES = 1_000_000
#: longest text value of a row (a message, a task name, a model path) [characters]
MAX_TEXT = 20_000
_INT_KEYS = ("variant", "task_index")


def write_row(cache: Path, key: str, row: dict) -> dict:
    """Write ``row`` as ``<cache>/<key>.json`` (atomic rename); returns it as read back."""
    text = json.dumps(row, sort_keys=False)
    tmp = cache / f".{key}.{os.getpid()}.tmp"
    tmp.write_text(text)
    os.replace(tmp, cache / f"{key}.json")
    return json.loads(text)


def _problem(row: object, job: Job) -> str | None:
    """Why ``row`` is not a cached row of ``job`` (None: it is)."""
    if not isinstance(row, dict):
        return f"a JSON {type(row).__name__}, not a table"
    for k in _INT_KEYS:
        v = row.get(k)
        if isinstance(v, bool) or not isinstance(v, int):
            return f"{k} = {str(v)[:40]!r} is not an integer"
    if row.get("key") != job.key:
        return f"key {str(row.get('key'))[:40]!r} is not this job's ({job.key})"
    if row.get("status") not in STATUSES:
        return f"status {str(row.get('status'))[:40]!r}; valid: {', '.join(STATUSES)}"
    for k in ("task", "message"):
        if not isinstance(row.get(k), str):
            return f"{k} is not a text"
    missing = [k for k in job.inputs if k not in row]
    if missing:
        return f"the input(s) {', '.join(missing)} are missing"
    for k, v in row.items():
        if not isinstance(k, str) or len(k) > 200:
            return "a column name is not a short text"
        if isinstance(v, str):
            if len(v) > MAX_TEXT:
                return f"{k} is a text of {len(v):,} characters (at most {MAX_TEXT:,})"
        elif v is not None and not isinstance(v, (bool, int, float)):
            return f"{k} is a JSON {type(v).__name__}, not a number"
        elif isinstance(v, int) and not isinstance(v, bool) and abs(v) > 2**53:
            return f"{k} = {str(v)[:40]} is not a number a float holds"
    return None


def read_row(cache: Path, job: Job) -> dict | None:
    """The cached row of ``job``, or None when there is none or it is not fit to use (then a
    :class:`StudyWarning` says why; the row is computed again)."""
    path = cache / f"{job.key}.json"
    try:
        if not path.is_file():
            return None
        size = path.stat().st_size
        if size > MAX_ROW_BYTES:
            problem: str | None = f"{size:,} bytes, more than a row's {MAX_ROW_BYTES:,}"
        else:
            row = json.loads(path.read_text(encoding="utf-8"))
            problem = _problem(row, job)
    except (OSError, ValueError, RecursionError) as exc:
        problem = f"not readable as JSON ({type(exc).__name__})"
    if problem is None:
        row["message"] = " ".join(row["message"].split())
        return row
    warnings.warn(
        f"study cache: {path} is not a row of this study ({problem}); computed again",
        StudyWarning,
        stacklevel=3,
    )
    return None
