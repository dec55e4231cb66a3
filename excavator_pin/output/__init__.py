"""Output folders: every result set committed into ``--out DIR`` in one step.

:mod:`.commit` (the staging folder, the lock of a folder, the manifest), :mod:`.swap` (the
commit itself: the run's files swapped in by one rename of a pointer, and its settling),
:mod:`.signals` (signals unwind a run like Ctrl-C, and wait while a commit renames) and
:mod:`.paths` (names the file system can hold). Used by the command line and by
:func:`excavator_pin.pipeline.save`.

May import: nothing of the package but the shared modules (errors, ``__version__``).
"""
