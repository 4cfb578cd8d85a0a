"""Obstacles' names in the top view, written so that no two texts overprint.

Names are abbreviated first (:func:`short_names`: a zone's ``file#name`` is
``name``, unless two obstacles would then share it). Each name is written at its
footprint's centre (names of coincident obstacles stacked in one text); once the
panel's limits are final, :func:`place_names` measures every text of the top view
and keeps a name where it overprints nothing written before it (the other texts,
snapshot and event labels, are kept where they are), or nudges it up or down a
little to a free place (crossing as few lines and markers as it can). A name that
finds no place is replaced by a number, at its place or the nearest free place
around it, and listed beside that number in the legend (the numbered key); a number
with no free place anywhere near is left off the map and listed with a dash. Names
are not written for a world of more than :data:`MAX_NAMED` static obstacles (a
city): they would only hide the map.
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
#: above the paths (3, 4) when a name cannot keep off them, below the markers (5, 6)
NAME_ZORDER = 4.5
#: a light box under a name, so that it reads over a hatched or dark footprint
NAME_BOX = dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.6)
#: pixels kept free around each text when testing for overprinting
CLEARANCE_PX = 1.5
#: how far a name is nudged up or down (in its font size) to find a free place, at most:
#: further, it would leave its footprint
NUDGES = (0.0, 1.0, -1.0, 2.0, -2.0)
#: how far (in rings of places around its anchor) a number is moved, at most
MAX_RINGS = 2
#: how finely the lines names keep off are sampled
PATH_STEP_PX = 3.0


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
                fontsize=NAME_FONTSIZE, color="0.15", zorder=NAME_ZORDER, bbox=NAME_BOX,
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


class Taken:
    """The pixels already written on: boxes (x0, y0, x1, y1), tested all at once."""

    def __init__(self, boxes: np.ndarray) -> None:
        self.boxes = np.asarray(boxes, float).reshape(-1, 4)

    def add(self, box: Bbox) -> None:
        self.boxes = np.vstack([self.boxes, np.asarray(box.extents, float)])

    def count(self, box: Bbox) -> int:
        """How many taken boxes ``box``, with :data:`CLEARANCE_PX` around it, meets."""
        b, pad = self.boxes, CLEARANCE_PX
        return int(np.count_nonzero((box.x0 - pad < b[:, 2]) & (b[:, 0] < box.x1 + pad)
                                    & (box.y0 - pad < b[:, 3]) & (b[:, 1] < box.y1 + pad)))

    def hit(self, box: Bbox) -> bool:
        """Whether ``box``, with :data:`CLEARANCE_PX` around it, meets a taken box."""
        return self.count(box) > 0


def line_boxes(ax: Axes) -> np.ndarray:
    """(n, 4) small boxes along the lines and markers drawn in ``ax`` (the paths, start,
    goal, ...), a few pixels apart: a name is kept off them where it can be."""
    out = []
    for line in ax.lines:
        if len(line.get_xdata()) < 1 or line.get_gid() in (None, "space"):
            continue
        xy = ax.transData.transform(np.column_stack([line.get_xdata(), line.get_ydata()]))
        if line.get_marker() not in (None, "", "None", " "):
            half = line.get_markersize() * ax.figure.dpi / 72.0 / 2
            out.append(np.column_stack([xy - half, xy + half]))
        if line.get_linestyle() in ("None", "", " "):
            continue
        seg = np.diff(xy, axis=0)
        steps = np.maximum(np.ceil(np.hypot(seg[:, 0], seg[:, 1]) / PATH_STEP_PX), 1).astype(int)
        pts = [xy[:1]] + [xy[i] + seg[i] * (np.arange(1, k + 1)[:, None] / k)
                          for i, k in enumerate(steps)]
        pts = np.concatenate(pts)
        half = line.get_linewidth() * ax.figure.dpi / 72.0 / 2
        out.append(np.column_stack([pts - half, pts + half]))
    return np.concatenate(out) if out else np.zeros((0, 4))


def renderer_for(fig):
    """A renderer of the figure's size and resolution, to measure texts before any draw
    (Agg's: what ``savefig`` uses for PNG; texts measure alike in the other formats)."""
    from matplotlib.backends.backend_agg import RendererAgg

    w, h = fig.bbox.size
    return RendererAgg(int(np.ceil(w)), int(np.ceil(h)), fig.dpi)


def place_names(ax: Axes) -> list[tuple[str, str]]:
    """Make the names in ``ax`` overprint nothing (call it once the limits are final):
    each is kept at its place or nudged to the nearest free one (off the other texts and,
    where it can be, off the paths); failing that numbered; returns the numbered key,
    ``(number or "-", names)``, for the legend."""
    names = [t for t in ax.texts if is_name(t) and t.get_text()]
    if not names:
        return []
    renderer = renderer_for(ax.figure)
    ax.apply_aspect()  # the limits the draw will use (equal aspect, adjusted data limits)
    texts = Taken(np.array([text_extent(t, renderer).extents for t in ax.texts
                            if t.get_visible() and not is_name(t)]))
    lines = Taken(line_boxes(ax))
    key: list[tuple[str, str]] = []
    for text in names:
        box = _nudged(text, renderer, texts, lines)
        if box is not None:
            texts.add(box)
            continue
        listed = ", ".join(text.get_text().split("\n"))
        number = str(sum(1 for k, _ in key if k != "-") + 1)
        text.set_text(number)
        text.set_gid(text.get_gid().replace("name:", "name-number:", 1))
        box = _free_place(text, renderer, texts, MAX_RINGS)
        if box is None:
            text.set_visible(False)
            key.append(("-", listed))
        else:
            texts.add(box)
            key.append((number, listed))
    return key


def _nudged(text: Text, renderer, texts: Taken, lines: Taken) -> Bbox | None:
    """Move ``text`` to the place of :data:`NUDGES` (up or down from its anchor) that
    meets no text and the fewest ``lines`` (the first of equals); its extent there, or
    None (put back) when each meets a text."""
    ax = text.axes
    anchor = np.asarray(text.get_position(), float)
    base = ax.transData.transform(anchor)
    height = text.get_fontsize() * ax.figure.dpi / 72.0  # pixels
    best: tuple[int, np.ndarray, Bbox] | None = None
    for dy in NUDGES:
        at = ax.transData.inverted().transform(base + (0.0, dy * height))
        text.set_position(at)
        box = text_extent(text, renderer)
        if texts.hit(box):
            continue
        crossed = lines.count(box)
        if best is None or crossed < best[0]:
            best = (crossed, at, box)
        if crossed == 0:
            break
    if best is None:
        text.set_position(anchor)
        return None
    text.set_position(best[1])
    return best[2]


def _free_place(text: Text, renderer, taken: Taken, rings: int) -> Bbox | None:
    """Move ``text`` to the free place nearest its anchor (itself, then rings of eight
    places, a text's height and half its width apart); its extent there, or None (put
    back) when every place meets ``taken``."""
    ax = text.axes
    anchor = np.asarray(text.get_position(), float)
    base = ax.transData.transform(anchor)
    box = text_extent(text, renderer)
    step = np.array([0.6 * box.width + 2 * CLEARANCE_PX, box.height + 2 * CLEARANCE_PX])
    for ring in range(rings + 1):
        offsets = [(0.0, 0.0)] if ring == 0 else [
            (ring * step[0] * np.cos(a), ring * step[1] * np.sin(a))
            for a in np.linspace(np.pi / 2, np.pi / 2 + 2 * np.pi, 8, endpoint=False)]
        for dx, dy in offsets:
            text.set_position(ax.transData.inverted().transform(base + (dx, dy)))
            box = text_extent(text, renderer)
            if not taken.hit(box):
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
