"""Obstacles' names in the top view, written so that no two texts overprint.

Names are abbreviated first (:func:`short_names`: a zone's ``file#name`` is
``name``, unless two obstacles would then share it). Each name is written at its
footprint's centre (names of coincident obstacles stacked in one text); once the
panel's limits are final, :func:`place_names` measures every text of the top view
and keeps a name where it overprints nothing written before it (the other texts,
snapshot and event labels, are kept where they are). A name that would overprint
is replaced by a number, at its place or the nearest free place around it, and
listed beside that number in the legend (the numbered key); a number with no free
place anywhere near is left off the map and listed with a dash. Names are not
written for a world of more than :data:`MAX_NAMED` static obstacles (a city):
they would only hide the map.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.text import Text
    from matplotlib.transforms import Bbox

#: beyond this many static obstacles (a city) their names would only hide the map
MAX_NAMED = 40
NAME_FONTSIZE = 7
#: a light box under a name, so that it reads over a hatched or dark footprint
NAME_BOX = dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.6)
#: pixels kept free around each text when testing for overprinting
CLEARANCE_PX = 1.5
#: how far (in text heights) a number is moved, at most, to find a free place
MAX_RINGS = 3


def short_names(names: Iterable[str]) -> dict[str, str]:
    """Each name's abbreviation: the part after the last ``#`` (what the file calls it),
    or the whole name when another obstacle would have the same abbreviation."""
    names = list(names)
    short = {n: n.rsplit("#", 1)[-1] for n in names}
    counts: dict[str, int] = {}
    for s in short.values():
        counts[s] = counts.get(s, 0) + 1
    return {n: (s if counts[s] == 1 else n) for n, s in short.items()}


def draw_names(ax: Axes, names: list[tuple[np.ndarray, str]]) -> None:
    """Names at their footprints' centres; names of coincident obstacles stacked (none
    for a world of more than :data:`MAX_NAMED`). Texts carry gid ``name:A+B``."""
    if not names or len(names) > MAX_NAMED:
        return
    pts = np.array([c for c, _ in names])
    close = 0.02 * max(float(np.ptp(pts[:, 0])), float(np.ptp(pts[:, 1])), 1.0)
    groups: list[tuple[np.ndarray, list[str]]] = []
    for c, name in names:
        for gc, members in groups:
            if np.linalg.norm(gc - c) <= close:
                members.append(name)
                break
        else:
            groups.append((c, [name]))
    for c, members in groups:
        ax.text(c[0], c[1], "\n".join(members), ha="center", va="center",
                fontsize=NAME_FONTSIZE, color="0.15", zorder=2.5, bbox=NAME_BOX,
                gid="name:" + "+".join(members))


def is_name(text: Text) -> bool:
    gid = text.get_gid()
    return isinstance(gid, str) and gid.startswith("name:")


def text_extent(text: Text, renderer) -> Bbox:
    """The pixels a text covers: its glyphs and, for an annotation with a box, the box."""
    from matplotlib.transforms import Bbox

    box = text.get_window_extent(renderer)
    patch = text.get_bbox_patch()
    if patch is not None:
        text.update_bbox_position_size(renderer)
        box = Bbox.union([box, patch.get_window_extent(renderer)])
    return box


def overprints(box: Bbox, others: list[Bbox]) -> bool:
    pad = CLEARANCE_PX
    return any(box.x0 - pad < o.x1 and o.x0 < box.x1 + pad and box.y0 - pad < o.y1
               and o.y0 < box.y1 + pad for o in others)


def renderer_for(fig):
    """A renderer of the figure's size and resolution, to measure texts before any draw
    (Agg's: what ``savefig`` uses for PNG; texts measure alike in the other formats)."""
    from matplotlib.backends.backend_agg import RendererAgg

    w, h = fig.bbox.size
    return RendererAgg(int(np.ceil(w)), int(np.ceil(h)), fig.dpi)


def place_names(ax: Axes) -> list[tuple[str, str]]:
    """Make the names in ``ax`` overprint nothing (call it once the limits are final);
    returns the numbered key, ``(number or "-", names)``, for the legend."""
    names = [t for t in ax.texts if is_name(t) and t.get_text()]
    if not names:
        return []
    renderer = renderer_for(ax.figure)
    ax.apply_aspect()  # the limits the draw will use (equal aspect, adjusted data limits)
    kept = [text_extent(t, renderer) for t in ax.texts if t.get_visible() and not is_name(t)]
    key: list[tuple[str, str]] = []
    for text in names:
        box = text_extent(text, renderer)
        if not overprints(box, kept):
            kept.append(box)
            continue
        listed = ", ".join(text.get_text().split("\n"))
        number = str(sum(1 for k, _ in key if k != "-") + 1)
        text.set_text(number)
        text.set_gid(text.get_gid().replace("name:", "name-number:", 1))
        box = _free_place(text, renderer, kept)
        if box is None:
            text.set_visible(False)
            key.append(("-", listed))
        else:
            kept.append(box)
            key.append((number, listed))
    return key


def _free_place(text: Text, renderer, kept: list[Bbox]) -> Bbox | None:
    """Move ``text`` to the free place nearest its anchor (rings of eight places, a text
    height apart); its extent there, or None (put back) when every place overprints."""
    ax = text.axes
    anchor = np.asarray(text.get_position(), float)
    base = ax.transData.transform(anchor)
    box = text_extent(text, renderer)
    step = 1.2 * max(box.height, box.width)
    for ring in range(MAX_RINGS + 1):
        offsets = [(0.0, 0.0)] if ring == 0 else [
            (ring * step * np.cos(a), ring * step * np.sin(a))
            for a in np.linspace(np.pi / 2, np.pi / 2 + 2 * np.pi, 8, endpoint=False)]
        for dx, dy in offsets:
            text.set_position(ax.transData.inverted().transform(base + (dx, dy)))
            box = text_extent(text, renderer)
            if not overprints(box, kept):
                return box
    text.set_position(anchor)
    return None


def add_key(ax: Axes, key: list[tuple[str, str]]) -> None:
    """The numbered key as legend entries: the number as the marker, the names beside it
    (before the legend is made). Entries carry gid ``key:N``."""
    for number, listed in key:
        marker = f"${number}$" if number != "-" else "_"
        ax.plot([], [], ls="none", marker=marker, color="0.15", ms=7 if len(number) < 2 else 9,
                label=listed, gid=f"key:{number}")
