"""The matplotlib figure class of mprc's figures: a figure that shows itself as a PNG image where
an IPython display (a notebook) asks for one, without pyplot."""

from __future__ import annotations

import io

from matplotlib.figure import Figure

__all__ = ["PngFigure"]


class PngFigure(Figure):
    """A `matplotlib.figure.Figure` with a PNG representation: a notebook shows it as the cell's
    value even where pyplot was never used (where it was, matplotlib's own display of figures
    draws it instead, once all the same)."""

    def _repr_png_(self) -> bytes:
        """The figure as PNG bytes, at the figure's dpi and cropped to what is drawn, as a notebook
        shows pyplot's figures."""
        buffer = io.BytesIO()
        self.savefig(buffer, format="png", bbox_inches="tight")
        return buffer.getvalue()
