"""Showing a figure on screen (``traj4d plot --show``): the one place that calls ``show()``.

The figures are built unregistered with pyplot (:func:`~.layout.new_figure`), so
:func:`show_in_window` hands one to pyplot first (``pyplot.figure(fig)`` gives an
untracked figure a canvas and a manager of the current backend), shows it until
its window is closed, and closes it. Both functions say why a window cannot be
opened instead of raising, so that the command line can print one line.
"""

from __future__ import annotations

import os
import sys
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from matplotlib.figure import Figure

#: platforms whose windows need an X11 or Wayland display named in the environment
_NEEDS_DISPLAY = ("linux", "freebsd", "openbsd", "netbsd")


def no_display() -> str | None:
    """Why no window can open here, or None when one may: on Linux and the BSDs neither
    ``DISPLAY`` nor ``WAYLAND_DISPLAY`` is set (macOS and Windows always have a desktop).
    Checked without importing matplotlib."""
    if sys.platform.startswith(_NEEDS_DISPLAY) and not (
            os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        return "no display (DISPLAY and WAYLAND_DISPLAY are unset)"
    return None


def show_in_window(fig: Figure) -> str | None:
    """Show ``fig`` in a window until it is closed; None when it was shown, else why it
    could not be: no display, matplotlib's backend has no windows (Agg, or MPLBACKEND
    naming a file format; pyplot also falls back to Agg when no GUI toolkit starts), or
    the backend failed."""
    problem = no_display()
    if problem is not None:
        return problem
    import matplotlib.pyplot as plt

    try:
        plt.figure(fig)
    except Exception as exc:  # the backend's toolkit failed to start
        text = " ".join(str(exc).split())
        return f"matplotlib's backend {plt.get_backend()!r} failed ({text})"
    try:
        if type(fig.canvas).required_interactive_framework is None:
            return f"matplotlib's backend {plt.get_backend()!r} does not open windows"
        plt.show()
        return None
    finally:
        plt.close(fig)
