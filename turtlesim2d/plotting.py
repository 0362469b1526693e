"""Small matplotlib helpers the kit's figures share.

:func:`label_points` labels marked points (the gain pairs on the stability region) so that
no two labels overlap and none covers a marker, at whatever size the figure ends up.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.artist import Artist
from matplotlib.lines import Line2D
from matplotlib.text import Text
from matplotlib.transforms import Bbox, IdentityTransform

from turtlesim2d.errors import InputError

__all__ = ["label_points"]


class _PointLabels(Artist):
    """Labels of marked points that never overlap each other or a marker.

    An artist (made by :func:`label_points`) that places its labels when the figure is
    drawn, once the layout is known. Nearby gain pairs, e.g. (1, 0), (2, 0.5) and (4, 1) on
    the stability region, stay readable at any figure size.

    Parameters
    ----------
    points : list of (float, float)
        The points, in data coordinates.
    texts : list of str
        One label per point.
    fontsize : str or float
        The labels' font size.

    Attributes
    ----------
    boxes : list of matplotlib.transforms.Bbox
        Where the labels were drawn last (display coordinates), in the order of ``points``.
    """

    #: Directions tried around a point, in order.
    DIRECTIONS = ((1, 1), (1, -1), (-1, 1), (-1, -1), (1, 0), (-1, 0), (0, 1), (0, -1))
    #: Distances tried from the point (typographic points).
    STEPS = (5.0, 10.0, 16.0, 24.0, 34.0, 46.0)

    def __init__(self, points: list[tuple[float, float]], texts: list[str],
                 fontsize: str | float = "small") -> None:
        super().__init__()
        self.set_zorder(5)  # above filled contours and lines
        if len(points) != len(texts):
            raise InputError(f"give one label per point: {len(points)} points, "
                             f"{len(texts)} labels")
        self.points, self.texts, self.fontsize = list(points), list(texts), fontsize
        self.boxes: list[Bbox] = []

    def _spot(self, xy: np.ndarray, size: tuple[float, float], avoid: list[Bbox],
              frame: Bbox, ppx: float) -> tuple[Bbox, float]:
        """Return the first free box for a label of ``size`` near ``xy``, and its distance."""
        w, h = size
        first: tuple[Bbox, float] | None = None
        for step in self.STEPS:
            for dx, dy in self.DIRECTIONS:
                x0 = xy[0] + dx * step * ppx - (w if dx < 0 else w / 2 if dx == 0 else 0.0)
                y0 = xy[1] + dy * step * ppx - (h if dy < 0 else h / 2 if dy == 0 else 0.0)
                box = Bbox.from_bounds(x0, y0, w, h)
                first = first or (box, step)
                inside = frame.x0 <= x0 and x0 + w <= frame.x1 and frame.y0 <= y0 \
                    and y0 + h <= frame.y1
                padded = Bbox.from_bounds(x0 - ppx, y0 - ppx, w + 2 * ppx, h + 2 * ppx)
                if inside and not any(padded.overlaps(b) for b in avoid):
                    return box, step
        assert first is not None
        return first

    def draw(self, renderer: Any) -> None:
        """Place the labels for the present layout and draw them (matplotlib calls this).

        Parameters
        ----------
        renderer : matplotlib.backend_bases.RendererBase
            The renderer.
        """
        if not self.get_visible() or self.axes is None:
            return
        ppx = renderer.points_to_pixels(1.0)
        pts = self.axes.transData.transform(np.asarray(self.points, dtype=float))
        r = 3.5 * ppx  # a marker of 6 points and its edge
        markers = [Bbox.from_bounds(x - r, y - r, 2 * r, 2 * r) for x, y in pts]
        self.boxes = []
        for xy, label in zip(pts, self.texts, strict=True):
            text = Text(0.0, 0.0, label, fontsize=self.fontsize, ha="left", va="bottom",
                        transform=IdentityTransform())
            text.set_figure(self.figure)
            ext = text.get_window_extent(renderer)
            box, step = self._spot(xy, (ext.width, ext.height), self.boxes + markers,
                                   self.axes.bbox, ppx)
            text.set_position((box.x0, box.y0))
            if step > self.STEPS[1]:
                end = (min(max(xy[0], box.x0), box.x1), min(max(xy[1], box.y0), box.y1))
                leader = Line2D([xy[0], end[0]], [xy[1], end[1]], lw=0.6, color="0.2",
                                transform=IdentityTransform())
                leader.set_figure(self.figure)
                leader.draw(renderer)
            text.draw(renderer)
            self.boxes.append(box)
        self.stale = False

    def get_window_extent(self, renderer: Any = None) -> Bbox:
        """Return an empty box: the labels stay inside the axes and take no layout room.

        Parameters
        ----------
        renderer : matplotlib.backend_bases.RendererBase, optional
            Unused.

        Returns
        -------
        matplotlib.transforms.Bbox
            ``Bbox.null()``.
        """
        return Bbox.null()


def label_points(ax: Any, points: list[tuple[float, float]], texts: list[str],
                 fontsize: str | float = "small") -> Artist:
    """Label points of an axes so that no two labels overlap and none covers a marker.

    The labels are placed each time the figure is drawn, for its final layout: each takes
    the first free spot around its point (up right, down right, up left, ...), further out
    in steps, inside the axes, with a thin leader line when it had to move away.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes.
    points : list of (float, float)
        The points, in data coordinates.
    texts : list of str
        One label per point.
    fontsize : str or float
        The labels' font size.

    Returns
    -------
    matplotlib.artist.Artist
        The labels' artist; after a draw its ``boxes`` are where each label went (display
        coordinates, in the order of ``points``).

    Raises
    ------
    InputError
        If there is not one label per point.
    """
    return ax.add_artist(_PointLabels(points, texts, fontsize))
