"""``--fit-task`` of simulate and compare.

Without the flag, a target the model cannot reach is an error that names its key and the
nearest feasible value (:func:`~excavator_pin.cycle.fit.nearest_feasible`); with it, the task
is fitted (a stage of :func:`excavator_pin.pipeline.run_cycle`), each change printed, and the
fitted task written beside the outputs as ``fitted_task.toml``
(:func:`excavator_pin.pipeline.save.write_fitted`).
"""

from __future__ import annotations

from ..pipeline.save import FITTED


def add_fit_arg(parser) -> None:
    """``--fit-task``."""
    parser.add_argument(
        "--fit-task",
        action="store_true",
        help="when a target of the task is out of reach on a model, move it to the nearest "
        f"feasible value (printed) and write the fitted task to DIR/{FITTED}",
    )
