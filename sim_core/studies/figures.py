"""The figures' matplotlib: pyplot on the Agg backend (no display), and a figure saved as a PNG
and closed. One place for what every report and study figure shares."""

from __future__ import annotations

from pathlib import Path

FIG_DPI = 110


def pyplot():
    try:
        import matplotlib
    except ImportError:  # a base dependency; said in one line if an install left it out
        raise ValueError("report: matplotlib is not installed (pip install -e . installs it)") from None

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=FIG_DPI)
    pyplot().close(fig)
    return Path(path)
