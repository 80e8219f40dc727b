"""Figures of the model studies (taichi_flap.studies), drawn only from the study's run folder
(summary.json and its CSV files), in the package style of taichi_flap.figures.style.

- sensitivity: figures/sensitivity.png (Figure 3-13), figures/reoptimised_kinematics.png (Figure 3-14)
- convergence: figures/grid_convergence.png (Figure 3-7), figures/grid_candidates.png
- plunge: figures/plunge_lift.png (Figure 3-9), figures/plunge_induced_flow.png (Figure 3-10)
"""
from __future__ import annotations

from pathlib import Path

from matplotlib.colors import LogNorm
from matplotlib.ticker import FormatStrFormatter, NullFormatter
import numpy as np

from . import style as ps
from ..model.parameters import PARAMETERS
from .style import pyplot as _plt
from .run_figures import _save, load_run
from ..runs.files import read_json

WITH = dict(ps.WITH, color="C0")  # with induced flow: solid
WITHOUT = dict(ps.WITHOUT, color="C0")  # without: dotted

TICK_LABELS = {**{p.key: p.math_symbol for p in PARAMETERS}, "power_to_weight_W_per_kg": "P/W"}


def _parameter_label(key: str) -> str:
    """'weaving_amplitude_deg' -> '$\\phi_m$'; 'hindwing.weaving_amplitude_deg' -> 'hind $\\phi_m$'."""
    pair, _, name = key.rpartition(".")
    label = TICK_LABELS.get(name, name)
    return f"{pair[:-4]} {label}" if pair else label


def study_figures(run_dir, pdf=False) -> list:
    """All figures of a study run folder (by its summary's `study`)."""
    run_dir = Path(run_dir)
    study = read_json(run_dir / "summary.json").get("study")
    if study == "sensitivity":
        out = [sensitivity_figure(run_dir, pdf)]
        if (run_dir / "reoptimisation.csv").is_file():
            out.append(reoptimisation_figure(run_dir, pdf))
        return out
    if study == "convergence":
        return [grid_convergence_figure(run_dir, pdf), grid_candidates_figure(run_dir, pdf)]
    if study == "plunge":
        return plunge_figures(run_dir, pdf)
    raise ValueError(f"{run_dir}: not a study run folder (study = {study!r})")


MARKERS = ("o", "s", "^", "v", "D", "P", "X", "<", ">", "h")
LINESTYLES = ("-", "--", "-.", ":", (0, (5, 1, 1, 1, 1, 1)))


def sensitivity_figure(run_dir, pdf=False) -> Path:
    """Figure 3-13: % change of total force and power against % change of each input."""
    plt = _plt()
    run_dir, s, h = load_run(run_dir, "sensitivity.csv")
    fig, axes = plt.subplots(1, 2, figsize=(10.0, 4.4), sharex=True)
    inputs = list(dict.fromkeys(h["input"].tolist()))
    for i, key in enumerate(inputs):
        sel = h["input"] == key
        order = np.argsort(h["change_percent"][sel])
        x = h["change_percent"][sel][order]
        style = dict(color=f"C{i % 10}", marker=MARKERS[i % len(MARKERS)], ms=4,
                     ls=LINESTYLES[i % len(LINESTYLES)], lw=1.1)  # told apart without colour too
        label = str(h["symbol"][sel][0])
        axes[0].plot(x, h["force_change_percent"][sel][order], label=label, **style)
        axes[1].plot(x, h["power_change_percent"][sel][order], label=label, **style)
    b = s["baseline"]
    axes[0].set(xlabel="change of the input (%)", ylabel="change of total force F (%)",
                title=f"(a) total force F = W |(L/W, T/W)|, baseline {b['total_force_N'] * 1e3:.4g} mN")
    axes[1].set(xlabel="change of the input (%)", ylabel="change of power P (%)",
                title=f"(b) power P, baseline P/W = {b['power_to_weight_W_per_kg']:.4g} W/kg")
    for ax in axes:
        ax.axhline(0.0, color="0.5", lw=0.8)
        ax.axvline(0.0, color="0.5", lw=0.8)
    axes[1].legend(title="input", fontsize=8, loc="center left", bbox_to_anchor=(1.0, 0.5))
    fig.suptitle(f"{s['case']}: one-at-a-time sensitivity (Table 3-9 inputs)")
    return _save(fig, run_dir / "figures" / "sensitivity.png", pdf)


def reoptimisation_figure(run_dir, pdf=False) -> Path:
    """Figure 3-14: change of the optimised kinematics (% of the baseline optimum) per input change."""
    plt = _plt()
    run_dir, s, h = load_run(run_dir, "reoptimisation.csv")
    inputs = list(dict.fromkeys(h["input"].tolist()))
    fig, axes = plt.subplots(len(inputs), 1, figsize=(9.0, 3.2 * len(inputs) + 0.6), squeeze=False)
    for ax, key in zip(axes[:, 0], inputs):
        sel = h["input"] == key
        params = list(dict.fromkeys(h["parameter"][sel].tolist()))
        changes = sorted(set(h["input_change_percent"][sel].tolist()))
        width = 0.8 / max(len(changes), 1)
        big = 0.0
        for j, ch in enumerate(changes):
            vals = []
            for p in params:
                m = sel & (h["parameter"] == p) & (h["input_change_percent"] == ch)
                vals.append(float(h["change_percent_of_baseline"][m][0]) if np.any(m) else np.nan)
            vals = np.array(vals)
            big = max(big, float(np.nanmax(np.abs(vals))) if np.any(np.isfinite(vals)) else 0.0)
            ax.bar(np.arange(len(params)) + (j - (len(changes) - 1) / 2) * width, np.nan_to_num(vals), width,
                   label=f"{ch:+.0f} %", color=f"C{j}")
        if big > 100.0:
            ax.set_yscale("symlog", linthresh=10.0)
        ax.axhline(0.0, color="0.5", lw=0.8)
        ax.set_xticks(np.arange(len(params)))
        ax.set_xticklabels([_parameter_label(p) for p in params])
        ax.set(ylabel="change of the optimum (% of baseline)",
               title=f"input {key} changed" + (" (symlog scale)" if big > 100.0 else ""))
        ax.legend(title=f"change of {key}", fontsize=8, loc="center left", bbox_to_anchor=(1.0, 0.5))
    axes[-1, 0].set_xlabel("optimised kinematic parameter (and P/W)")
    fig.suptitle(f"{s['case']}: change of the optimised kinematics")
    return _save(fig, run_dir / "figures" / "reoptimised_kinematics.png", pdf)


def grid_convergence_figure(run_dir, pdf=False) -> Path:
    """Figure 3-7: L/W and P/W normalised by the finest grid against span elements and time steps."""
    plt = _plt()
    run_dir, s, h = load_run(run_dir, "convergence.csv")
    tol = s["tolerance_percent"] / 100.0
    fig, axes = plt.subplots(1, 2, figsize=(10.0, 4.2), sharey=True)
    for ax, sweep, key, other, label in (
            (axes[0], "span", "span_elements", "time_steps", "span elements n_s (-)"),
            (axes[1], "time", "time_steps", "span_elements", "time steps n_t (-)")):
        sel = h["sweep"] == sweep
        order = np.argsort(h[key][sel])
        n = h[key][sel][order]
        ax.axhspan(1 - tol, 1 + tol, color="0.85", alpha=0.6, lw=0, label=f"±{s['tolerance_percent']:g} % of finest")
        ax.plot(n, h["lift_normalised"][sel][order], "o-", color="C0", ms=4, label="L/W")
        ax.plot(n, h["power_normalised"][sel][order], "s--", color="C1", ms=4, label="P/W")
        ax.axhline(1.0, color="0.5", lw=0.8)
        ax.set_xscale("log")
        ax.set_xticks(n)  # the grids themselves, as plain integers (not 2x10^1)
        ax.set_xticklabels([str(int(v)) for v in n])
        ax.xaxis.set_minor_formatter(NullFormatter())
        fixed = int(h[other][sel][0])
        orders = s["observed_order"][key]
        txt = ", ".join(f"{q}: p = {orders[k]['order']:.2f}" if orders[k]["order"] is not None else f"{q}: p n/a"
                        for q, k in (("L/W", "lift_to_weight"), ("P/W", "power_to_weight")))
        ax.set(xlabel=label, title=f"({'a' if sweep == 'span' else 'b'}) at {fixed} "
                                   f"{'time steps' if sweep == 'span' else 'span elements'}; {txt}")
        ax.title.set_fontsize(9)
    axes[0].set_ylabel("value / value on the finest grid (-)")
    ps.legend_right(axes[1])
    f = s["finest_grid"]
    fig.suptitle(f"{s['case']}: grid convergence, normalised by {f['span_elements']} x {f['time_steps']}")
    return _save(fig, run_dir / "figures" / "grid_convergence.png", pdf)


def grid_candidates_figure(run_dir, pdf=False) -> Path:
    """Largest deviation of L/W and P/W from the finest grid over the candidate grids."""
    plt = _plt()
    run_dir, s, h = load_run(run_dir, "convergence.csv")
    sel = h["sweep"] == "candidate"
    ns = sorted(set(h["span_elements"][sel].astype(int).tolist()))
    nt = sorted(set(h["time_steps"][sel].astype(int).tolist()))
    dev = np.full((len(ns), len(nt)), np.nan)
    for a, b, ln, pn in zip(h["span_elements"][sel], h["time_steps"][sel], h["lift_normalised"][sel],
                            h["power_normalised"][sel]):
        dev[ns.index(int(a)), nt.index(int(b))] = 100.0 * max(abs(ln - 1.0), abs(pn - 1.0))
    finest = (len(ns) - 1, len(nt) - 1)
    shown = dev.copy()
    shown[finest] = np.nan  # the reference itself
    positive = shown[np.isfinite(shown) & (shown > 0)]
    floor = float(positive.min()) if positive.size else 1e-6
    fig, ax = plt.subplots(figsize=(6.8, 5.0))
    # small deviation dark, large bright (viridis, not reversed), on a log scale of the deviation itself
    im = ax.imshow(np.maximum(shown, floor), origin="lower", cmap="viridis", aspect="auto",
                   norm=LogNorm(vmin=floor, vmax=max(float(np.nanmax(shown)) if positive.size else 1.0, floor * 10)))
    for i in range(len(ns)):
        for j in range(len(nt)):
            text = "ref" if (i, j) == finest else f"{dev[i, j]:.2g}"
            bright = (i, j) == finest or (np.isfinite(shown[i, j]) and im.norm(max(shown[i, j], floor)) > 0.5)
            ax.text(j, i, text, ha="center", va="center", fontsize=7, color="k" if bright else "w")
    c = s.get("coarsest_grid_within_tolerance")
    if c:
        i, j = ns.index(c["span_elements"]), nt.index(c["time_steps"])
        ax.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, ec="C3", lw=2.0,
                                   label=f"coarsest within {s['tolerance_percent']:g} %: "
                                         f"{c['span_elements']} x {c['time_steps']}"))
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(0.0, -0.14))
    ax.set_xticks(range(len(nt)))
    ax.set_xticklabels(nt)
    ax.set_yticks(range(len(ns)))
    ax.set_yticklabels(ns)
    ax.grid(False)
    ax.set(xlabel="time steps n_t (-)", ylabel="span elements n_s (-)",
           title=f"{s['case']}:\nlargest deviation of L/W and P/W from the finest grid (%)")
    bar = fig.colorbar(im, ax=ax, label="largest deviation from the finest grid (%), log scale")
    bar.ax.yaxis.set_major_formatter(FormatStrFormatter("%g"))
    bar.ax.yaxis.set_minor_formatter(FormatStrFormatter("%g"))
    return _save(fig, run_dir / "figures" / "grid_candidates.png", pdf)


NOT_BUNDLED = "experimental lift of Ol et al. not bundled: model only"


def plunge_figures(run_dir, pdf=False) -> list:
    """Figure 3-9 (lift over the cycle and against alpha at 75 % span) and Figure 3-10 (w_rel, alpha)."""
    plt = _plt()
    run_dir, s, h = load_run(run_dir, "plunge.csv")
    name = s["case"]
    x = h["cycle_fraction"]
    p = s["parameters"]
    out = []

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10.0, 4.2))
    a1.plot(x, h["lift_coefficient"], label="present model, with induced flow", **WITH)
    a1.plot(x, h["lift_coefficient_no_induction"], label="present model, without induced flow", **WITHOUT)
    a1.axhline(0.0, color="0.5", lw=0.8)
    a1.axvline(0.5, color="0.7", lw=0.8, ls="--")
    a1.set(xlabel="t/T (-)  (downstroke, then upstroke)", ylabel="lift coefficient C_L (-)", title="(a) over the cycle")
    a2.plot(h["alpha_75_deg"], h["lift_coefficient"], label="present model, with induced flow", **WITH)
    a2.plot(h["alpha_75_no_induction_deg"], h["lift_coefficient_no_induction"],
            label="present model, without induced flow", **WITHOUT)
    a2.axhline(0.0, color="0.5", lw=0.8)
    a2.set(xlabel="angle of attack α at 75 % span (deg)", ylabel="lift coefficient C_L (-)",
           title="(b) against the angle of attack")
    for ax in (a1, a2):
        ax.text(0.0, -0.2, NOT_BUNDLED, transform=ax.transAxes, fontsize=7, color="0.35", va="top")
    fig.suptitle(f"{name}: pure plunge, h0 = {p['plunge_amplitude_75_over_chord']:.2f} c, "
                 f"k = {p['reduced_frequency_k']:.3f}, St = {p['strouhal_number']:.3f}, "
                 f"Re = {p['reynolds_number']:.2g}")
    fig.tight_layout()
    ps.legend_below(fig, [a1, a2], ncol=2)
    out.append(ps.save(fig, run_dir / "figures" / "plunge_lift.png", ps.formats_of(pdf), layout=False))

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(6.4, 5.6), sharex=True)
    a1.plot(x, h["w_rel_75_m_s"], label="with induced flow", **WITH)
    a1.plot(x, h["w_rel_75_no_induction_m_s"], label="without induced flow", **WITHOUT)
    a1.set(ylabel="w_rel at 75 % span (m/s)", title=f"{name}: induced-flow effect at 75 % span")
    a2.plot(x, h["alpha_75_deg"], label="with induced flow", **WITH)
    a2.plot(x, h["alpha_75_no_induction_deg"], label="without induced flow", **WITHOUT)
    a2.axhline(0.0, color="0.5", lw=0.8)
    a2.set(xlabel="t/T (-)", ylabel="α at 75 % span (deg)")
    ps.legend_right(a1)
    for ax in (a1, a2):
        ax.axvline(0.5, color="0.7", lw=0.8, ls="--")
    out.append(_save(fig, run_dir / "figures" / "plunge_induced_flow.png", pdf))
    return out
