"""Matplotlib figures made headless and saved deterministically (no timestamp)."""

from __future__ import annotations

import io


def pyplot():
    """matplotlib.pyplot on the Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def png_bytes(fig, **kwargs) -> bytes:
    """The figure as PNG bytes, without the metadata that would differ between runs; the
    figure is closed."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", metadata={"Software": None}, **kwargs)
    pyplot().close(fig)
    return buf.getvalue()
