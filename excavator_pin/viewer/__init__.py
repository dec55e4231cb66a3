"""The views: a meshcat scene of the machine and its cycle, and offline HTML pages.

May import: :mod:`excavator_pin.model` and the results of the procedures; it never computes
physics of its own.
"""

from .scene import COLOUR_BY, Viewer, export_html

__all__ = ["COLOUR_BY", "Viewer", "export_html"]
