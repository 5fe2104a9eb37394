"""A matplotlib figure written to a PNG file, as every report and command of mprc writes its figures."""

from __future__ import annotations

from pathlib import Path

__all__ = ["save_png"]


def save_png(fig, path: Path, dpi: int) -> Path:
    """``fig`` written to ``path`` at ``dpi`` dots per inch, then closed; returns ``path``.

    ``fig.tight_layout()`` leaves a placeholder layout engine behind, and for any layout engine
    ``savefig`` draws the whole figure once more (without rendering it) before it draws it. The
    placeholder lays nothing out, so it is dropped first: the same pixels (compared on every figure
    of `mprc reproduce`, `mprc design`, `mprc compare`, `mprc sweep` and `mprc simulate --plot`),
    one draw fewer. A real layout engine (``layout="constrained"``) is kept and runs as usual.
    """
    import matplotlib
    import matplotlib.pyplot as plt
    from matplotlib.layout_engine import PlaceHolderLayoutEngine

    if isinstance(fig.get_layout_engine(), PlaceHolderLayoutEngine):
        # (None means the rc's engine where figure.autolayout or constrained_layout.use is set)
        with matplotlib.rc_context({"figure.autolayout": False, "figure.constrained_layout.use": False}):
            fig.set_layout_engine(None)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path
