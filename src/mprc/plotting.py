"""The figures of mprc: each drawn on a figure of its own canvas, never through pyplot's global
state, and written to a PNG file.

mprc never changes matplotlib's backend nor registers a figure with pyplot: a notebook or an
application that draws its own figures keeps its backend, and a figure that mprc returns is
shown once (in a notebook through its repr), not again by pyplot at the end of the cell.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["subplots", "save_png"]


def subplots(
    nrows: int = 1, ncols: int = 1, *, figsize: tuple[float, float], layout: str | None = None, **kwargs
):
    """A new figure and its axes, as ``matplotlib.pyplot.subplots(nrows, ncols, figsize=figsize,
    layout=layout, **kwargs)`` returns them, but drawn on the figure's own Agg canvas: pyplot does
    not hold it (nothing to close; it goes when the last reference goes) and the backend is left as
    it is. The figure is a `mprc.png_figure.PngFigure`, which a notebook shows as the cell's value.
    ``figsize`` in inches; ``kwargs`` as ``Figure.subplots`` (``sharex``, ``squeeze``,
    ``gridspec_kw``, ...). Returns ``(figure, axes)``."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from mprc.png_figure import PngFigure

    fig = PngFigure(figsize=figsize, layout=layout)
    FigureCanvasAgg(fig)
    return fig, fig.subplots(nrows, ncols, **kwargs)


def save_png(fig, path: Path, dpi: int) -> Path:
    """``fig`` (a figure of `subplots`) written to ``path`` at ``dpi`` dots per inch; returns ``path``.

    ``fig.tight_layout()`` leaves a placeholder layout engine behind, and for any layout engine
    ``savefig`` draws the whole figure once more (without rendering it) before it draws it. The
    placeholder lays nothing out, so it is dropped first: the same pixels (compared on every figure
    of `mprc reproduce`, `mprc design`, `mprc compare`, `mprc sweep` and `mprc simulate --plot`),
    one draw fewer. A real layout engine (``layout="constrained"``) is kept and runs as usual.
    """
    import matplotlib
    from matplotlib.layout_engine import PlaceHolderLayoutEngine

    if isinstance(fig.get_layout_engine(), PlaceHolderLayoutEngine):
        # (None means the rc's engine where figure.autolayout or constrained_layout.use is set)
        with matplotlib.rc_context({"figure.autolayout": False, "figure.constrained_layout.use": False}):
            fig.set_layout_engine(None)
    fig.savefig(path, dpi=dpi)
    return path
