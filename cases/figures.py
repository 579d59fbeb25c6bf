"""Finishing the cases' line plots the same way: a legend and a light grid on each panel,
a tight layout, an atomic write (brittle.atomic.save_figure)."""
from __future__ import annotations

from brittle.atomic import save_figure


def finish(fig, axes, path, dpi=150):
    """Legend (small type) and grid on every axis of `axes`, tight layout; returns the Path written."""
    for ax in axes:
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    return save_figure(fig, path, dpi=dpi)
