"""Figures of a run folder, drawn only from what the run wrote (summary.json, time_history.csv,
iteration_history.csv,
sweep.csv and the sub-folders' summaries), in the one style of taichi_flap.figures.style.

Evaluation (and the optimum of an optimisation): forces.png (L/W, T/W), power.png, angle_of_attack.png,
induction.png, angles.png, chord_sticks.png (the chord at the history station along its path, side
and top view), spanwise.png, optionally wing_motion.gif. Optimisation: convergence.png, optimum_kinematics.png.
Sweep: sweep.png (figures of merit, small multiples), sweep_kinematics.png (all parameters, bounds).
Angles in degrees on axes; every file name and what it shows is listed in docs/OUTPUTS.md.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from . import style as ps
from ..model.cycle_means import treated_power
from ..model.parameters import PARAMETERS
from .style import DPI, STYLE, WITH, WITHOUT  # noqa: F401  (re-exported: notebook, study_plots)
from ..runs.warnings import bounds_of, on_bounds  # noqa: F401  (on_bounds: re-exported)
from ..runs.names import ITERATION_HISTORY, SPANWISE, SWEEP_TABLE, TIME_HISTORY
from ..runs.files import read_csv, read_json


def _old_or_new(table, prefix, name):
    """A column by its name, or by the name runs written before the rename used ("radial" for the
    tangential induction a′, which acts in the stroke plane)."""
    key = prefix + name
    return table[key] if key in table else table[prefix + name.replace("tangential", "radial")]

def load_run(run_dir, table=TIME_HISTORY):
    """A run folder's path, its summary.json and one of its CSV tables."""
    run_dir = Path(run_dir)
    return run_dir, read_json(run_dir / "summary.json"), read_csv(run_dir / table)


def _plt():  # kept for callers of the former private helper
    return ps.pyplot()


def _save(fig, path, pdf=False):
    return ps.save(fig, path, ps.formats_of(pdf=pdf))


def _pairs(h) -> list:
    """[(column prefix, style key, label)] of the wing pairs in a history (taichi_flap.runs.names:
    'forewing.' / 'hindwing.' for two pairs, no prefix for one)."""
    if "hindwing.weaving_angle_deg" in h:
        return [("forewing.", "fore", "forewing"), ("hindwing.", "hind", "hindwing")]
    return [("", "", "")]


def _cycle_axes(ax, h, xlabel=True):
    first = _pairs(h)[0][0]
    ps.shade_downstrokes(ax, h["cycle_fraction"], h[first + "downstroke"]) if first + "downstroke" in h else None
    ax.set_xlim(0.0, 1.0)
    if xlabel:
        ax.set_xlabel("t/T (-), grey: downstroke of the forewing" if len(_pairs(h)) == 2
                      else "t/T (-), grey: downstroke")


def _station(s) -> str:
    """Where the element histories are taken: 'r/R = 78.1 % span' (the kernels' "75 %" element)."""
    r = _pair_value(s, "forewing", "history_station_r_over_R")
    return f"{100 * r:.1f} % span" if r is not None else "75 % span"


def _pair_value(s, pair, key):
    """A per-pair figure of a summary: by_pair.<pair>.<key> for two pairs, <key> for one."""
    return s["by_pair"].get(pair, {}).get(key) if "by_pair" in s else s.get(key)


def _fmt(v, decimals=3):
    """Fixed decimals (a force ratio 3, a power in W/kg 2): round-off such as 4.5e-13 reads 0.000;
    a figure the run could not define (null in summary.json, NaN) reads 'undefined'."""
    if v is None or not np.isfinite(v):
        return "undefined"
    return f"{v:.{decimals}f}"


def evaluation_figures(run_dir, pdf=False, fig_dir=None, svg=False, animation=False) -> list:
    """The cycle figures of an evaluation run folder (list of PNG paths)."""
    formats = ps.formats_of(pdf, svg)
    run_dir, s, h = load_run(run_dir, TIME_HISTORY)
    fig_dir = Path(fig_dir) if fig_dir else run_dir / "figures"
    out = [forces_figure(s, h, fig_dir / "forces.png", formats),
           power_figure(s, h, fig_dir / "power.png", formats),
           angle_of_attack_figure(s, h, fig_dir / "angle_of_attack.png", formats),
           induction_figure(s, h, fig_dir / "induction.png", formats),
           angles_figure(s, h, fig_dir / "angles.png", formats),
           chord_stick_figure(s, h, fig_dir / "chord_sticks.png", formats)]
    if (run_dir / SPANWISE).is_file():
        out.append(spanwise_figure(s, np.load(run_dir / SPANWISE), fig_dir / "spanwise.png", formats))
    if animation:
        out.append(wing_motion_animation(s, h, fig_dir / "wing_motion.gif"))
    return out


def run_figures(run_dir, pdf=False, svg=False, animation=False) -> list:
    """Every figure of a run folder, by its kind (evaluation, optimisation, sweep)."""
    run_dir = Path(run_dir)
    kind = read_json(run_dir / "summary.json").get("kind")
    if kind == "evaluation":
        return evaluation_figures(run_dir, pdf=pdf, svg=svg, animation=animation)
    if kind == "optimisation":
        out = [convergence_figure(run_dir, pdf, svg), optimum_kinematics_figure(run_dir, pdf, svg)]
        if (run_dir / "optimum" / TIME_HISTORY).is_file():
            out += evaluation_figures(run_dir / "optimum", pdf=pdf, svg=svg, animation=animation,
                                      fig_dir=run_dir / "figures")
        return out
    if kind == "sweep":
        return sweep_figures(run_dir, pdf, svg)
    raise ValueError(f"{run_dir}: no figures for a run of kind {kind!r}")


def forces_figure(s, h, path, formats=("png",)) -> Path:
    """L/W and T/W over the cycle: total (black), per pair (two pairs), without induced flow
    (dotted), downstrokes shaded, cycle means marked at the right edge."""
    pairs = _pairs(h)
    fig, axes = ps.figure(2, 1, width=7.2, height=5.6, sharex=True)
    for ax, q, label, mean_key in ((axes[0, 0], "lift_to_weight", "L/W (-)", "lift_to_weight"),
                                   (axes[1, 0], "thrust_to_weight", "T/W (-)", "thrust_to_weight")):
        x = h["cycle_fraction"]
        ax.plot(x, h[q], color=ps.COLOURS["total"], label="total, with induced flow", **WITH)
        ax.plot(x, h[q + "_no_induction"], color=ps.COLOURS["total"], lw=1.0,
                label="total, without induced flow", **WITHOUT)
        if len(pairs) == 2:
            for pre, key, name in pairs:
                ax.plot(x, h[f"{pre}{q}"], color=ps.COLOURS["lift" if q == "lift_to_weight" else "thrust"],
                        ls=ps.PAIR_STYLE[key], lw=1.1, label=f"{name}, with induced flow")
        ax.axhline(1.0 if q == "lift_to_weight" else 0.0, color="0.6", lw=0.7)
        ps.mark_mean(ax, s[mean_key], "C3" if q == "lift_to_weight" else "C0",
                     f"cycle mean {label.split()[0]} = {_fmt(s[mean_key])} (with induced flow)")
        ax.set_ylabel(label)
        _cycle_axes(ax, h, xlabel=ax is axes[1, 0])
    axes[0, 0].set_title(f"{s['case']}: lift and thrust over the cycle (forces / weight)")
    ps.legend_right(axes[0, 0])
    ps.legend_right(axes[1, 0], handles=[h_ for h_, lab in zip(*axes[1, 0].get_legend_handles_labels())
                                         if lab.startswith("cycle mean")])
    return ps.save(fig, path, formats)


def _counted(x, s):
    """The power the model counts (Eq. 3-25): |P| or max(P, 0) by the negative_power option."""
    return treated_power(x, s.get("settings", {}).get("model", {}).get("negative_power", "abs"))


def power_figure(s, h, path, formats=("png",)) -> Path:
    """(a) signed aerodynamic and inertial power; (b) the power counted in the cycle mean
    (|P| or its positive part), per component and in total, cycle means marked."""
    pairs = _pairs(h)
    x = h["cycle_fraction"]
    fig, axes = ps.figure(2, 1, width=7.2, height=5.8, sharex=True)
    a, b = axes[0, 0], axes[1, 0]
    if len(pairs) == 2:
        for pre, key, name in pairs:
            for comp in ("aero", "inertial"):
                a.plot(x, h[f"{pre}power_{comp}_W_per_kg"], color=ps.COLOURS[comp], ls=ps.PAIR_STYLE[key],
                       label=f"{'aerodynamic' if comp == 'aero' else 'inertial'}, {name}")
    else:
        a.plot(x, h["power_aero_W_per_kg"], color=ps.COLOURS["aero"], label="aerodynamic", **WITH)
        a.plot(x, h["power_inertial_W_per_kg"], color=ps.COLOURS["inertial"], label="inertial", **WITH)
    a.plot(x, h["power_aero_no_induction_W_per_kg"], color=ps.COLOURS["aero"], lw=1.0,
           label="aerodynamic (all pairs), without induced flow", **WITHOUT)
    a.axhline(0.0, color="0.6", lw=0.7)
    a.set(ylabel="P/W, signed (W/kg)",
          title=f"{s['case']}: (a) power delivered to the wings, signed (with induced flow)")
    rule = s.get("settings", {}).get("model", {}).get("negative_power", "abs")
    counted_label = "|P|" if rule == "abs" else "max(P, 0)"
    aero = sum(_counted(h[f"{pre}power_aero_W_per_kg"], s) for pre, _, _ in pairs)
    iner = sum(_counted(h[f"{pre}power_inertial_W_per_kg"], s) for pre, _, _ in pairs)
    b.plot(x, aero, color=ps.COLOURS["aero"], label=f"aerodynamic {counted_label}")
    b.plot(x, iner, color=ps.COLOURS["inertial"], label=f"inertial {counted_label}")
    b.plot(x, h["power_total_W_per_kg"], color=ps.COLOURS["total"], label="total (aero + inertial)")
    if len(pairs) == 2:
        for pre, key, name in pairs:
            tot = _counted(h[f"{pre}power_aero_W_per_kg"], s) + _counted(h[f"{pre}power_inertial_W_per_kg"], s)
            b.plot(x, tot, color="0.45", ls=ps.PAIR_STYLE[key], lw=1.0, label=f"total, {name}")
    p = s["power_to_weight_W_per_kg"]
    for comp, colour in (("aero", ps.COLOURS["aero"]), ("inertial", ps.COLOURS["inertial"]), ("total", "k")):
        ps.mark_mean(b, p[comp], colour, f"cycle mean, {comp}: {_fmt(p[comp], 2)} W/kg")
    b.set(ylabel=f"P/W counted, {counted_label} (W/kg)",
          title=f"(b) power counted in the cycle mean (negative_power: {rule})")
    for ax in (a, b):
        _cycle_axes(ax, h, xlabel=ax is b)
        ps.legend_right(ax)
    return ps.save(fig, path, formats)


def spanwise_figure(s, arrays, path, formats=("png",)) -> Path:
    """Lift per metre of span along the wing (cycle mean and snapshots), and the mean |alpha| and
    induction factors per element, from spanwise.npz; forewing solid, hindwing dashed."""
    two = "forewing.r_over_R" in arrays.files
    pairs = [("forewing.", "fore", "forewing"), ("hindwing.", "hind", "hindwing")] if two else [("", "", "")]
    fig, axes = ps.figure(1, 2, width=10.0, height=3.8)
    a, b = axes[0, 0], axes[0, 1]
    phases = arrays["cycle_fraction"]
    cmap = ps.pyplot().get_cmap("viridis")
    for pre, key, name in pairs:
        r = arrays[pre + "r_over_R"]
        which = f", {name}" if name else ""
        for k, phase in enumerate(phases):
            a.plot(r, arrays[pre + "lift_per_span_N_per_m_snapshots"][k] * 1e3, color=cmap(k / len(phases)),
                   ls=ps.PAIR_STYLE[key], lw=0.8, label=f"t/T = {phase:.3f}" if pre == pairs[0][0] else None)
        a.plot(r, arrays[pre + "lift_per_span_N_per_m_mean"] * 1e3, color="k", ls=ps.PAIR_STYLE[key], lw=2.0,
               label="cycle mean" + which)
        b.plot(r, arrays[pre + "alpha_deg_mean"], color=ps.COLOURS["alpha"], ls=ps.PAIR_STYLE[key],
               label="mean |α|" + which)
    a.axhline(0.0, color="0.6", lw=0.7)
    a.set(xlabel="r/R (-)", ylabel="lift per span, both wings (mN/m)",
          title=f"{s['case']}: lift along the span (with induced flow as run)")
    b.set(xlabel="r/R (-)", ylabel="mean |α| (deg)", title="angle of attack along the span")
    bi = b.twinx()
    for pre, key, name in pairs:
        which = f", {name}" if name else ""
        bi.plot(arrays[pre + "r_over_R"], arrays[pre + "axial_induction_mean"], color=ps.COLOURS["induction_axial"],
                ls=ps.PAIR_STYLE[key], lw=1.0, label="mean a" + which)
        bi.plot(arrays[pre + "r_over_R"], _old_or_new(arrays, pre, "tangential_induction_mean"),
                color=ps.COLOURS["induction_tangential"], ls=ps.PAIR_STYLE[key], lw=1.0, label="mean a′" + which)
    bi.set_ylabel("mean induction factor (-)")
    bi.grid(False)
    ps.legend_right(a, fontsize=7)
    handles = [h_ for ax in (b, bi) for h_ in ax.get_legend_handles_labels()[0]]
    bi.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.22, 1.0), borderaxespad=0.0)
    return ps.save(fig, path, formats)


def unwrap_alpha_deg(alpha_deg):
    """alpha in degrees, wrapped to [-90, 90) by the model (alpha is defined modulo 180 deg),
    made continuous over the cycle (np.unwrap with period 180 deg), mean kept in (-90, 90]."""
    a = np.unwrap(np.asarray(alpha_deg, float), period=180.0)
    shift = 180.0 * np.round(np.mean(a) / 180.0)
    return a - shift


def angle_of_attack_figure(s, h, path, formats=("png",)) -> Path:
    pairs = _pairs(h)
    x = h["cycle_fraction"]
    fig, axes = ps.figure(1, 1, width=7.2, height=3.8)
    ax = axes[0, 0]
    for pre, key, name in pairs:
        suffix = f", {name}" if name else ""
        ax.plot(x, unwrap_alpha_deg(h[f"{pre}alpha_75_deg"]), color=ps.COLOURS["alpha"], ls=ps.PAIR_STYLE[key],
                label="with induced flow" + suffix)
    ax.plot(x, unwrap_alpha_deg(h[pairs[0][0] + "alpha_75_no_induction_deg"]), color="0.3", lw=1.0,
            label="without induced flow" + (", forewing" if len(pairs) == 2 else ""), **WITHOUT)
    ax.set(ylabel=f"α at {_station(s)} (deg)", title=f"{s['case']}: angle of attack (unwrapped, period 180°)")
    _cycle_axes(ax, h)
    ps.legend_right(ax)
    return ps.save(fig, path, formats)


def induction_figure(s, h, path, formats=("png",)) -> Path:
    pairs = _pairs(h)
    x = h["cycle_fraction"]
    fig, axes = ps.figure(1, 1, width=7.2, height=3.6)
    ax = axes[0, 0]
    for pre, key, name in pairs:
        which = f", {name}" if name else ""
        ax.plot(x, h[pre + "axial_induction_75"], color=ps.COLOURS["induction_axial"], ls=ps.PAIR_STYLE[key],
                label="axial a" + which)
        ax.plot(x, _old_or_new(h, pre, "tangential_induction_75"), color=ps.COLOURS["induction_tangential"], ls=ps.PAIR_STYLE[key],
                label="tangential a′" + which)
    ind = s.get("induction", {})
    ax.set(ylabel=f"induction factor at {_station(s)} (-)",
           title=f"{s['case']}: induction factors; {100 * ind.get('limited_fraction', float('nan')):.1f} % "
                 f"of element-steps at a limiter, {100 * ind.get('degenerate_fraction', float('nan')):.1f} % "
                 f"with no induced flow")
    _cycle_axes(ax, h)
    ps.legend_right(ax)
    return ps.save(fig, path, formats)


def angles_figure(s, h, path, formats=("png",)) -> Path:
    """phi, theta, eta in three panels; forewing solid, hindwing dashed."""
    pairs = _pairs(h)
    x = h["cycle_fraction"]
    fig, axes = ps.figure(3, 1, width=7.2, height=6.4, sharex=True)
    for ax, (name, sym) in zip(axes[:, 0], (("weaving", "φ"), ("flapping", "θ"), ("pitching", "η"))):
        for pre, key, pname in pairs:
            ax.plot(x, h[f"{pre}{name}_angle_deg"], color=ps.COLOURS[name], ls=ps.PAIR_STYLE[key],
                    label=pname or None)
        ax.set_ylabel(f"{name} {sym} (deg)")
        _cycle_axes(ax, h, xlabel=ax is axes[-1, 0])
    axes[0, 0].set_title(f"{s['case']}: wing kinematics (Eqs. 3-4..3-6)")
    if len(pairs) == 2:
        ps.legend_right(axes[0, 0])
    return ps.save(fig, path, formats)


def _sticks(h, pre):
    le = np.stack([h[f"{pre}leading_edge_75_{a}_over_R"] for a in "xyz"], axis=1)
    te = np.stack([h[f"{pre}trailing_edge_75_{a}_over_R"] for a in "xyz"], axis=1)
    return le, te


def _downstroke(h, pre):
    return h[f"{pre}downstroke"] > 0.5


def _tip(h, pre):
    return np.stack([h[f"{pre}tip_{a}_over_R"] for a in "xyz"], axis=1)


def chord_stick_figure(s, h, path, formats=("png",), n_sticks=32) -> Path:
    """The chord at the history station along its path over one cycle (the stick diagram of the
    field), at true aspect: side views (y, z: looking along the span axis x) of the downstroke and
    of the upstroke apart, so that neither hides the other, and a top view (y, x) of the whole
    cycle. Downstroke sticks blue, upstroke orange; a dot marks the leading edge; the paths of the
    station (grey) and of the wing tip (dotted) are drawn; the start is a black square and arrows
    give the direction of motion. One row per wing pair."""
    pairs = _pairs(h)
    direction = s.get("settings", {}).get("model", {}).get("flight_direction", "-y")
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    data = {}
    for tag, key, name in pairs:
        le, te = _sticks(h, tag)
        tip = _tip(h, tag)
        data[tag] = (le, te, 0.5 * (le + te), tip)
        allp = np.concatenate([le, te, tip, np.zeros((1, 3))])
        lo, hi = np.minimum(lo, allp.min(axis=0)), np.maximum(hi, allp.max(axis=0))
    lo, hi = lo - 0.04, hi + 0.04
    wy, wz, wx = hi[1] - lo[1], hi[2] - lo[2], hi[0] - lo[0]
    plt = ps.pyplot()
    n = len(pairs)
    # side views stacked at full width (a planar stroke is wide and flat at true aspect), the top
    # view beside them; heights follow the data so that the aspect stays true
    side_h = min(max(6.8 * wz / wy, 1.0), 4.0)
    row_h = max(2 * side_h + 0.9, 3.6 * wx / wy + 0.9)
    fig = plt.figure(figsize=(11.0, row_h * n + 0.5), layout="constrained")
    gs = fig.add_gridspec(2 * n, 2, width_ratios=(2.0, 1.0))
    for w, (tag, key, name) in enumerate(pairs):
        le, te, centre, tip = data[tag]
        down = _downstroke(h, tag)
        idx = np.unique(np.linspace(0, len(centre) - 2, n_sticks).round().astype(int))
        station = _pair_value(s, name or "forewing", "history_station_r_over_R")
        where = f"{100 * station:.1f} % span" if station else "the history station"
        views = ((1, 2, "y/R (-)", "z/R (-)", "downstroke, side view", down),
                 (1, 2, "y/R (-)", "z/R (-)", "upstroke, side view", ~down),
                 (1, 0, "y/R (-)", "x/R (-)", "whole cycle, top view", np.ones_like(down)))
        places = (gs[2 * w, 0], gs[2 * w + 1, 0], gs[2 * w:2 * w + 2, 1])
        for v, (i, j, xl, yl, title, sel) in enumerate(views):
            ax = fig.add_subplot(places[v])
            ax.plot(tip[:, i], tip[:, j], color="0.55", lw=0.8, ls=":", label="wing-tip path")
            ax.plot(centre[:, i], centre[:, j], color="0.6", lw=0.8, label=f"path of the chord centre at {where}")
            for k in idx[sel[idx]]:
                c = "C0" if down[k] else "C1"
                ax.plot([te[k, i], le[k, i]], [te[k, j], le[k, j]], color=c, lw=1.3)
                ax.plot(le[k, i], le[k, j], "o", color=c, ms=2.8)
            ax.plot([], [], color="C0", marker="o", ms=2.8, label="chord in the downstroke (dot: the edge moving ahead)")
            ax.plot([], [], color="C1", marker="o", ms=2.8, label="chord in the upstroke (dot: the edge moving ahead)")
            for k in idx[1::3]:
                if sel[k]:
                    a, b = centre[k], centre[min(k + 2, len(centre) - 1)]
                    ax.annotate("", xy=(b[i], b[j]), xytext=(a[i], a[j]),
                                arrowprops=dict(arrowstyle="-|>", color="0.25", lw=0.8, mutation_scale=9))
            ax.plot([], [], marker=">", color="0.25", ls="none", label="direction of motion")
            if sel[0]:
                ax.plot(centre[0, i], centre[0, j], "s", color="k", ms=5, label="start (t = 0)")
            ax.plot([0], [0], "+", color="k", ms=8, label="wing base")
            ax.set_xlim(lo[i], hi[i])
            ax.set_ylim(lo[j], hi[j])
            ax.set_aspect("equal", adjustable="box")
            if v != 0:  # the two side views share the y axis of the figure: labelled once, below
                ax.set_xlabel(xl + f", head towards {direction}")
            else:
                ax.tick_params(labelbottom=False)
            ax.set_ylabel(yl)
            ax.set_title((f"{name}: " if name else "") + title, loc="left")
            if w == n - 1 and v == 2:
                ax.legend(loc="upper left", bbox_to_anchor=(0.0, -0.22), borderaxespad=0.0)
    fig.suptitle(f"{s['case']}: chord at {where} every 1/{len(idx)} cycle (stick diagram, true aspect)", y=1.04)
    return ps.save(fig, path, formats, layout=False)


def wing_motion_animation(s, h, path, frames=40) -> Path:
    """wing_motion.gif: the chord at the history station and the span line (base to tip) moving
    over one cycle, side and top view, through matplotlib's PillowWriter (pillow comes with
    matplotlib)."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    plt = ps.pyplot()
    pairs = _pairs(h)
    fig, axes = plt.subplots(1, 2, figsize=(7.0, 3.4))
    artists = []
    for tag, key, name in pairs:
        le, te = _sticks(h, tag)
        tip = _tip(h, tag)
        for ax, (i, j) in zip(axes, ((1, 2), (1, 0))):
            ax.plot(tip[:, i], tip[:, j], color="0.7", lw=0.7, ls=":")
            span_line, = ax.plot([], [], color="0.3", lw=1.0, ls=ps.PAIR_STYLE[key])
            stick, = ax.plot([], [], color="C0", lw=2.0, ls=ps.PAIR_STYLE[key])
            dot, = ax.plot([], [], "o", color="C0", ms=4)
            artists.append((le, te, tip, i, j, span_line, stick, dot, _downstroke(h, tag)))
    for ax, (xl, yl, title) in zip(axes, (("y/R (-)", "z/R (-)", "side view"), ("y/R (-)", "x/R (-)", "top view"))):
        ax.set(xlabel=xl, ylabel=yl, title=title, aspect="equal")
        ax.set_xlim(-1.1, 1.1)
        ax.set_ylim(-1.1, 1.1) if "z" in yl else ax.set_ylim(-0.1, 1.1)
    text = fig.suptitle("")
    n_t = len(h["cycle_fraction"])
    steps = np.linspace(0, n_t - 2, frames).round().astype(int)

    def draw(k):
        out = [text]
        for le, te, tip, i, j, span_line, stick, dot, down in artists:
            c = "C0" if down[k] else "C1"
            span_line.set_data([0, tip[k, i]], [0, tip[k, j]])
            stick.set_data([te[k, i], le[k, i]], [te[k, j], le[k, j]])
            stick.set_color(c)
            dot.set_data([le[k, i]], [le[k, j]])
            dot.set_color(c)
            out += [span_line, stick, dot]
        text.set_text(f"{s['case']}: t/T = {h['cycle_fraction'][k]:.2f} "
                      f"({'downstroke' if artists[0][-1][k] else 'upstroke'})")
        return out

    fig.tight_layout(rect=(0, 0, 1, 0.9))
    anim = FuncAnimation(fig, draw, frames=steps, blit=False)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    anim.save(path, writer=PillowWriter(fps=12), dpi=80)
    plt.close(fig)
    return path


# -- optimisation -------------------------------------------------------------------------------

OBJECTIVES = {  # objective -> (what the history's best_cost is, axis label, sign to the shown value)
    "min_power": ("P/W of the best", "P/W (W/kg)", 1.0),
    "max_efficiency": ("η = TV/P of the best (Eq. 3-47)", "η (-)", -1.0),
    "max_excess_force": ("F_a of the best (Eq. 3-52)", "F_a (-)", -1.0),
}


def convergence_figure(run_dir, pdf=False, svg=False) -> Path:
    """The optimiser's own objective against the iteration, with its constraints: (a) objective,
    (b) P/W with the power limit (unless it is the objective), (c) L/W (and T/W where
    constrained) with their limits, (d) the feasible fraction of the swarm."""
    run_dir, s, h = load_run(run_dir, ITERATION_HISTORY)
    mode = s["flight_mode"]
    objective = mode["objective"]
    what, ylabel, sign = OBJECTIVES[objective]
    c = s["constraints"]
    it = h["iteration"]
    feas = h["best_feasible"] > 0.5
    panels = ["objective"] + ([] if objective == "min_power" else ["power"]) + ["forces", "feasible"]
    fig, axes = ps.figure(len(panels), 1, width=7.2, height=1.9 * len(panels) + 0.6, sharex=True)
    for ax, panel in zip(axes[:, 0], panels):
        if panel == "objective":
            y = sign * h["best_cost"]
            ax.plot(it, y, color="C4", label=what)
            ax.plot(it[~feas], y[~feas], "x", color=ps.COLOURS["infeasible"], ms=4, label="best still infeasible")
            if objective == "min_power":
                ax.axhline(c["available_power_W_per_kg"], label="P/W limit (available power)", **ps.LIMIT)
            ax.set_ylabel(ylabel)
            ax.set_title(f"{s['case']}: swarm optimisation on the search grid, {mode['goal']}")
        elif panel == "power":
            ax.plot(it, h["best_power_to_weight_W_per_kg"], color=ps.COLOURS["power"], label="P/W of the best")
            ax.axhline(c["available_power_W_per_kg"], label="P/W limit (available power)", **ps.LIMIT)
            ax.set_ylabel("P/W (W/kg)")
        elif panel == "forces":
            ax.plot(it, h["best_lift_to_weight"], color=ps.COLOURS["lift"], label="L/W of the best")
            lmin = 1.0 if objective == "max_excess_force" else c["lift_to_weight_min_on_search_grid"]
            ax.axhline(lmin, label=f"L/W limit on the search grid ({lmin:g})", **ps.LIMIT)
            if mode["mode"] != "hover":
                ax.plot(it, h["best_thrust_to_weight"], color=ps.COLOURS["thrust"], label="T/W of the best")
                tmin = 0.0 if objective == "max_excess_force" else c["body_drag_to_weight"]
                ax.axhline(tmin, color="0.35", lw=0.9, ls=":", label=f"T/W limit ({tmin:g})")
            ax.set_ylabel("force / weight (-)")
        else:
            ax.plot(it, h["feasible_fraction"], color=ps.COLOURS["feasible"], label="feasible fraction of the swarm")
            ax.set_ylim(-0.03, 1.03)
            ax.set_ylabel("fraction (-)")
        ps.legend_right(ax)
    axes[-1, 0].set_xlabel(f"iteration (-); stopped: {s['stop_reason']} after {s['iterations']}")
    return ps.save(fig, run_dir / "figures" / "convergence.png", ps.formats_of(pdf, svg))


_flat_bounds = bounds_of


def _nested_kinematics(kin) -> dict:
    return kin if "forewing" in kin else {"forewing": kin}


def optimum_kinematics_figure(run_dir, pdf=False, svg=False) -> Path:
    """Every parameter of the optimum inside its bounds: one row per parameter, the position in
    [lower, upper] (0..1) with the value written; on a bound in red, fixed parameters grey."""
    run_dir = Path(run_dir)
    s = read_json(run_dir / "summary.json")
    bounds = _flat_bounds(s)
    kin = _nested_kinematics(s["optimum_kinematics"])
    edge = {(p, k) for p, k, _, _ in on_bounds(s)}
    pairs = list(kin)
    shown = [p for p in PARAMETERS if all(p.key in kin[pair] for pair in pairs)]  # a Fourier pair: f, beta
    fig, axes = ps.figure(1, 1, width=7.6, height=0.32 * len(shown) + 1.4)
    ax = axes[0, 0]
    markers = {"forewing": "o", "hindwing": "s"}
    for row, p in enumerate(shown):
        y = len(shown) - 1 - row
        ax.plot([0, 1], [y, y], color="0.8", lw=3, solid_capstyle="butt", zorder=1)
        texts = []
        for w, pair in enumerate(pairs):
            value = kin[pair][p.key]
            dy = 0.0 if len(pairs) == 1 else (0.18 if w == 0 else -0.18)
            if (pair, p.key) in bounds:
                lo, hi = bounds[(pair, p.key)]
                pos = (value - lo) / (hi - lo) if hi > lo else 0.5
                colour = ps.COLOURS["infeasible"] if (pair, p.key) in edge else "C0"
                texts.append(f"{value:.4g} in [{lo:g}, {hi:g}]" + (" ON BOUND" if (pair, p.key) in edge else ""))
            else:
                pos, colour = 0.5, "0.5"
                texts.append(f"{value:.4g} (fixed)")
            ax.plot(pos, y + dy, markers.get(pair, "o"), color=colour, ms=5, zorder=3)
        ax.text(1.04, y, "; ".join(f"{'fore ' if len(pairs) == 2 and i == 0 else 'hind ' if len(pairs) == 2 else ''}{t}"
                                   for i, t in enumerate(texts)),
                va="center", fontsize=7, transform=ax.get_yaxis_transform())
    ax.set_yticks(range(len(shown)))
    ax.set_yticklabels([p.label for p in reversed(shown)])
    ax.set_xlim(-0.05, 1.05)
    ax.set_xticks([0, 0.5, 1])
    ax.set_xticklabels(["lower bound", "mid", "upper bound"])
    ax.set_xlabel("position of the optimum within its bounds (-)")
    ax.grid(False)
    ax.plot([], [], "o", color="C0", label="inside its bounds")
    ax.plot([], [], "o", color=ps.COLOURS["infeasible"], label="on a bound (within 0.1 % of the range)")
    ax.plot([], [], "o", color="0.5", label="fixed (not optimised)")
    if len(pairs) == 2:
        ax.plot([], [], "o", color="k", mfc="none", label="forewing (upper row)")
        ax.plot([], [], "s", color="k", mfc="none", label="hindwing (lower row)")
    ax.set_title(f"{s['case']}: optimal kinematics within their bounds")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=3)
    return ps.save(fig, run_dir / "figures" / "optimum_kinematics.png", ps.formats_of(pdf, svg))


# -- sweeps -------------------------------------------------------------------------------------

SWEEP_PANELS = {  # key in sweep.csv -> axis label; drawn when present (Figures 4-9..4-13)
    "propulsive_efficiency": "η = TV/P (-)",
    "power_to_weight_W_per_kg": "P/W (W/kg)",
    "lift_to_weight": "L/W (-)",
    "thrust_to_weight": "T/W (-)",
    "specific_excess_force_vertical": "F_v = L/W − 1 (-)",
    "specific_excess_force_horizontal": "F_h = T/W (-)",
    "acceleration_g": "acceleration F_a (g)",
    "hindwing_lead_deg": "hindwing lead (deg)",
}
SWEEP_X = {"speed_m_s": "V (m/s)", "available_power_W_per_kg": "available P/W (W/kg)"}


def _conditions(run_dir, s, h):
    """Each condition's own summary (constraints, kinematics, bounds), in sweep.csv's order."""
    out = []
    for label in h.get("label", [r["label"] for r in s["conditions"]]):
        f = Path(run_dir) / str(label) / "summary.json"
        out.append(read_json(f) if f.is_file() else {})
    return out


def _grid(n, ncols):
    return (n + ncols - 1) // ncols, min(n, ncols)


def sweep_figures(run_dir, pdf=False, svg=False) -> list:
    """sweep.png: one small panel per figure of merit against the swept condition, feasible optima
    filled, infeasible open red; the P/W limit and the L/W limit drawn. sweep_kinematics.png: every
    optimised parameter with its bounds (grey lines), per pair."""
    run_dir, s, h = load_run(run_dir, SWEEP_TABLE)
    formats = ps.formats_of(pdf, svg)
    key = s["sweep_key"]
    x = h[key]
    order = np.argsort(x)
    conds = _conditions(run_dir, s, h)
    feas = h["feasible"] > 0.5
    panels = [k for k in SWEEP_PANELS if k in h]
    nrows, ncols = _grid(len(panels), 3)
    fig, axes = ps.figure(nrows, ncols, width=3.0 * ncols + 0.4, height=2.4 * nrows + 0.9, sharex=True)
    for ax, k in zip(axes.flat, panels):
        ax.plot(x[order], h[k][order], "-", color="0.6", lw=0.9, zorder=1)
        ax.plot(x[feas], h[k][feas], "o", color="C0", ms=5, label="optimum, feasible", zorder=3)
        ax.plot(x[~feas], h[k][~feas], "o", mfc="none", color=ps.COLOURS["infeasible"], ms=6,
                label="optimum, NOT feasible", zorder=3)
        if k == "power_to_weight_W_per_kg":
            limit = np.array([c.get("constraints", {}).get("available_power_W_per_kg", np.nan) for c in conds])
            ax.plot(x[order], limit[order], label="P/W limit (available power)", **ps.LIMIT)
        if k == "lift_to_weight":
            limit = np.array([c.get("constraints", {}).get("lift_to_weight_min", np.nan) for c in conds])
            ax.plot(x[order], limit[order], label="L/W limit", **{**ps.LIMIT, "ls": ":"})
        if k in ("thrust_to_weight", "specific_excess_force_vertical", "specific_excess_force_horizontal"):
            ax.axhline(0.0, color="0.6", lw=0.7)
        ax.set_ylabel(SWEEP_PANELS[k])
    for ax in axes.flat[len(panels):]:
        ax.set_visible(False)
    for ax in axes[-1, :]:
        ax.set_xlabel(SWEEP_X[key])
        ax.xaxis.set_tick_params(labelbottom=True)
    for j, ax in enumerate(axes.flat[:len(panels)]):
        if ax.get_subplotspec().is_last_row() is False and j + ncols >= len(panels):
            ax.set_xlabel(SWEEP_X[key])
            ax.xaxis.set_tick_params(labelbottom=True)
    fig.suptitle(f"{s['case']}: optimum at each condition (full grid)")
    fig.tight_layout()
    ps.legend_below(fig, axes, ncol=4)
    out = [ps.save(fig, run_dir / "figures" / "sweep.png", formats, layout=False)]
    out.append(sweep_kinematics_figure(run_dir, s, h, x, conds, formats))
    return out


def sweep_kinematics_figure(run_dir, s, h, x, conds, formats) -> Path:
    """All 14 parameters of each pair against the swept condition, bounds as grey lines, values on
    a bound ringed in red, fixed parameters marked as such."""
    pair_names = list(_nested_kinematics(conds[0]["optimum_kinematics"])) if conds and conds[0] else ["forewing"]
    nrows, ncols = _grid(len(PARAMETERS), 4)
    fig, axes = ps.figure(nrows, ncols, width=2.5 * ncols + 0.4, height=1.9 * nrows + 0.9, sharex=True)
    order = np.argsort(x)
    edge = [{(p, k) for p, k, _, _ in on_bounds(c)} for c in conds]
    for ax, p in zip(axes.flat, PARAMETERS):
        fixed = True
        for pair in pair_names:
            vals = np.array([_nested_kinematics(c["optimum_kinematics"])[pair].get(p.key, np.nan) if c else np.nan
                             for c in conds], float)  # a Fourier-form pair has f and beta of the 14
            ls = ps.PAIR_STYLE["hind" if pair == "hindwing" else "fore"]
            ax.plot(x[order], vals[order], "o" + ls, color="C0", ms=3.5, lw=1.0,
                    label=pair if len(pair_names) == 2 else "optimum")
            ring = np.array([(pair, p.key) in e for e in edge])
            if ring.any():
                ax.plot(x[ring], vals[ring], "o", mfc="none", color=ps.COLOURS["infeasible"], ms=8,
                        label="on a bound")
            b = _flat_bounds(conds[0]).get((pair, p.key)) if conds and conds[0] else None
            if b:
                fixed = False
                for v in b:
                    ax.axhline(v, color="0.5", lw=0.8, ls=ls, zorder=1)
        ax.plot([], [], color="0.5", lw=0.8, label="bounds")
        ax.set_ylabel(p.label + (" fixed" if fixed else ""))
        ax.yaxis.label.set_size(8)
    for ax in axes.flat[len(PARAMETERS):]:
        ax.set_visible(False)
    for ax in axes.flat:
        if ax.get_visible():
            ax.set_xlabel(SWEEP_X[s["sweep_key"]])
            ax.xaxis.set_tick_params(labelbottom=True)
    fig.suptitle(f"{s['case']}: optimal kinematics at each condition (grey lines: bounds)")
    fig.tight_layout()
    ps.legend_below(fig, axes, ncol=5)
    return ps.save(fig, Path(run_dir) / "figures" / "sweep_kinematics.png", formats, layout=False)
