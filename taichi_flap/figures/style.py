"""The one figure style of the package: every figure (run folders, studies, the notebook) draws
through these helpers, so that colours, line styles, legends, shading and file formats agree.

- colours name the quantity (lift, thrust, power ...), line styles name the variant: solid = with
  induced flow / forewing / total, dashed = hindwing, dotted = without induced flow;
- legends sit outside the axes (right of them or below the figure), never over data;
- downstroke half-strokes are shaded grey, upstroke half-strokes are left white;
- PNG at 150 dpi; PDF and SVG beside it on request (`formats=("png", "pdf", "svg")`).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

STYLE = {
    "figure.figsize": (6.4, 4.0),
    "axes.grid": True,
    "grid.alpha": 0.3,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "lines.linewidth": 1.5,
    "legend.frameon": False,
    "legend.fontsize": 8,
    "font.size": 9,
    "axes.titlesize": 9,
    "axes.formatter.useoffset": False,
}
DPI = 150
FORMATS = ("png", "pdf", "svg")

# what a colour means, in every figure
COLOURS = {
    "lift": "C0", "thrust": "C3", "aero": "C1", "inertial": "C2", "total": "k",
    "weaving": "C0", "flapping": "C2", "pitching": "C1", "alpha": "C4", "induction_axial": "C0",
    "induction_tangential": "C5", "power": "C1", "efficiency": "C4", "feasible": "C2", "infeasible": "C3",
}
# what a line style means, in every figure
PAIR_STYLE = {"fore": "-", "hind": "--", "": "-"}
WITH = dict(ls="-")
WITHOUT = dict(ls=":")
SHADE = dict(color="0.9", lw=0, zorder=0)
LIMIT = dict(color="0.35", lw=0.9, ls="--", zorder=1)  # a constraint or limit line
PAIR_LABEL = {"fore": "forewing", "hind": "hindwing", "": ""}


def pyplot():
    """matplotlib.pyplot on the Agg backend (no display needed), in the package style."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams.update(STYLE)
    return plt


def figure(nrows=1, ncols=1, width=6.4, height=4.0, **kw):
    plt = pyplot()
    fig, axes = plt.subplots(nrows, ncols, figsize=(width, height), squeeze=False, **kw)
    return fig, axes


def legend_right(ax, **kw):
    """A legend to the right of the axes (outside them: it cannot cover data)."""
    if not ax.get_legend_handles_labels()[0]:
        return None
    return ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, **kw)


def legend_below(fig, axes, ncol=4, **kw):
    """One legend for the figure, below all axes (outside them), from the labelled artists of the
    given axes (each label once)."""
    handles, labels = [], []
    for ax in np.ravel(axes):
        for h, lab in zip(*ax.get_legend_handles_labels()):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    if not handles:
        return None
    # hung below the figure's bottom edge; save() writes with bbox_inches="tight", which takes it in
    return fig.legend(handles, labels, loc="upper center", ncol=min(ncol, len(labels)),
                      bbox_to_anchor=(0.5, 0.0), **kw)


def shade_downstrokes(ax, x, downstroke, label=True):
    """Grey spans where `downstroke` (0/1 per time step) is 1; labelled once for the legend."""
    d = np.asarray(downstroke) > 0.5
    if not d.any():
        return
    edges = np.flatnonzero(np.diff(np.concatenate(([0], d.astype(int), [0]))))
    first = True
    for a, b in zip(edges[::2], edges[1::2]):
        ax.axvspan(x[a], x[min(b, len(x) - 1)], label="downstroke" if (label and first) else None, **SHADE)
        first = False


def mark_mean(ax, value, colour, label):
    """A horizontal dash-dot line at a cycle mean, labelled (with its value) for the legend; a mean
    the run could not define (None, NaN) draws no line (its label, 'undefined', stays in the legend)."""
    if value is None or not np.isfinite(value):
        ax.plot([], [], color=colour, lw=0.9, ls="-.", label=label)
        return
    ax.axhline(value, color=colour, lw=0.9, ls="-.", zorder=2, label=label)


def save(fig, path, formats=("png",), layout=True) -> Path:
    """Write the figure as path (.png) and, on request, beside it as PDF/SVG; close it.
    layout=False: the caller has laid the figure out (tight_layout with a rect, say)."""
    path = Path(path).with_suffix(".png")
    path.parent.mkdir(parents=True, exist_ok=True)
    if layout:
        fig.tight_layout()
    for fmt in formats:
        if fmt not in FORMATS:
            raise ValueError(f"figure format must be one of {FORMATS}, got {fmt!r}")
        fig.savefig(path.with_suffix("." + fmt), dpi=DPI, bbox_inches="tight")
    import matplotlib.pyplot as plt

    plt.close(fig)
    return path


def formats_of(pdf=False, svg=False) -> tuple:
    return ("png",) + (("pdf",) if pdf else ()) + (("svg",) if svg else ())
