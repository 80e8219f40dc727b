"""Every figure of a run folder, drawn for one wing pair (hawk moth) and two (dragonfly): axes
labelled, titled, no legend over plotted data; and the history columns the figures draw from.

Run folders are made once per test session (conftest.runs) on tiny grids (8 x 60, a few PSO
iterations); the figures are checked as drawn, before they are saved, by wrapping
taichi_flap.figures.style.save.
"""
import math

import numpy as np
import pytest

from conftest import CASES, tiny_case
from taichi_flap.figures import style as plot_style, run_figures as plots, studies as study_plots
from taichi_flap.model.cycle_means import treated_cycle_mean
from taichi_flap.runs.files import read_csv, read_json

def _data_points(fig):
    """Display coordinates of every plotted data point (lines and markers) of the figure."""
    pts = []
    for ax in fig.axes:
        for line in ax.get_lines():
            xy = np.asarray(line.get_xydata(), float)
            if xy.size == 0 or not line.get_visible():
                continue
            xy = xy[np.all(np.isfinite(xy), axis=1)]
            if line.get_transform() != ax.transData:  # axhline / axvline: drawn across, not data
                continue
            pts.append(ax.transData.transform(xy))
    return np.concatenate(pts) if pts else np.zeros((0, 2))


def check_figure(fig):
    """Axes labelled, a title, and no legend box over any plotted point (after drawing)."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    axes = [ax for ax in fig.axes if ax.get_visible() and ax.get_label() != "<colorbar>"]
    assert axes, "a figure without axes"
    assert fig._suptitle is not None or any(ax.get_title() for ax in axes), "no title"
    assert any(ax.get_xlabel() for ax in axes), "no x label"
    for ax in axes:
        labelled = [a.get_ylabel() or any(t.get_text() for t in a.get_yticklabels())
                    for a in ax.get_shared_y_axes().get_siblings(ax)]  # a shared y axis: labelled once
        assert any(labelled), f"no y label: {ax.get_title()}"
    legends = [ax.get_legend() for ax in fig.axes if ax.get_legend()] + list(fig.legends)
    pts = _data_points(fig)
    for leg in legends:
        box = leg.get_window_extent(renderer)
        inside = ((pts[:, 0] > box.x0) & (pts[:, 0] < box.x1) & (pts[:, 1] > box.y0) & (pts[:, 1] < box.y1))
        assert not inside.any(), f"legend over {int(inside.sum())} data points in {fig._suptitle or axes[0].get_title()}"
    return fig


@pytest.fixture
def checked(monkeypatch):
    """Wrap plot_style.save: every figure is checked before it is written; returns the list of
    (path, figure title, ylabels) saved."""
    seen = []
    original = plot_style.save

    def save(fig, path, formats=("png",), layout=True):
        if layout:
            fig.tight_layout()
        check_figure(fig)
        seen.append((path, fig._suptitle.get_text() if fig._suptitle else "",
                     [ax.get_ylabel() for ax in fig.axes]))
        return original(fig, path, formats, layout=False)

    monkeypatch.setattr(plot_style, "save", save)
    return seen


EVALUATION_FIGURES = {"forces.png", "power.png", "angle_of_attack.png", "induction.png", "angles.png",
                      "chord_sticks.png", "spanwise.png"}


@pytest.mark.parametrize("run", ["eval_1", "eval_2"])
def test_evaluation_figures(runs, run, checked, tmp_path):
    paths = plots.evaluation_figures(runs[run], fig_dir=tmp_path, svg=True)
    assert {p.name for p in paths} == EVALUATION_FIGURES
    for p in paths:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.with_suffix(".svg").is_file()
    ylabels = {p.name: labels for p, _, labels in checked}
    assert "L/W (-)" in ylabels["forces.png"] and "T/W (-)" in ylabels["forces.png"]
    assert any("counted" in y for y in ylabels["power.png"])


def test_two_pair_figures_show_each_pair(runs, checked, tmp_path):
    plots.evaluation_figures(runs["eval_2"], fig_dir=tmp_path)
    import matplotlib.pyplot as plt  # noqa: F401  (figures closed after the checks; labels kept)

    h = read_csv(runs["eval_2"] / "time_history.csv")
    for col in ("forewing.thrust_to_weight", "hindwing.thrust_to_weight", "forewing.power_aero_W_per_kg",
                "hindwing.power_inertial_W_per_kg", "hindwing.leading_edge_75_x_over_R", "hindwing.downstroke",
                "forewing.alpha_75_deg", "hindwing.alpha_75_no_induction_deg"):
        assert col in h, col
    titles = [t for _, t, _ in checked]
    assert any("chord" in t for t in titles)


def test_animation_is_a_gif(runs, tmp_path):
    from PIL import Image

    s = read_json(runs["eval_1"] / "summary.json")
    h = read_csv(runs["eval_1"] / "time_history.csv")
    path = plots.wing_motion_animation(s, h, tmp_path / "wing_motion.gif", frames=6)
    with Image.open(path) as im:
        assert im.format == "GIF" and im.n_frames == 6


@pytest.mark.parametrize("run", ["opt_1", "opt_2"])
def test_optimisation_figures(runs, run, checked):
    conv = plots.convergence_figure(runs[run])
    kin = plots.optimum_kinematics_figure(runs[run])
    assert conv.is_file() and kin.is_file()
    s = read_json(runs[run] / "summary.json")
    ylabels = checked[0][2]
    expected = {"min_power": "P/W (W/kg)", "max_excess_force": "F_a (-)"}[s["flight_mode"]["objective"]]
    assert ylabels[0] == expected  # the optimiser's own objective on top
    assert "fraction (-)" in ylabels and "force / weight (-)" in ylabels  # separate axes


def test_sweep_figures(runs, checked):
    paths = plots.sweep_figures(runs["sweep_2"])
    assert [p.name for p in paths] == ["sweep.png", "sweep_kinematics.png"]
    merit, kinematics = checked[0][2], checked[1][2]
    assert "L/W (-)" in merit and "P/W (W/kg)" in merit
    from taichi_flap.model.parameters import PARAMETERS

    shown = [y for y in kinematics if y]
    assert all(any(y.startswith(p.label) for y in shown) for p in PARAMETERS)  # all 14


def test_study_figures(tmp_path, checked):
    from taichi_flap import studies

    out = tmp_path / "conv"
    assert studies.main(["convergence", str(CASES / "hawkmoth_hover_sun_du.yaml"), "--span", "4,8,16",
                         "--steps", "20,40,80", "--out", str(out), "--no-figures"]) == 0
    import matplotlib.pyplot as plt

    originals = []

    def keep(fig, path, pdf=False):
        originals.append(fig)
        return plot_style.save(fig, path)

    study_plots._save, saved = keep, study_plots._save
    try:
        study_plots.study_figures(out)
    finally:
        study_plots._save = saved
    conv = originals[0]
    for ax in conv.axes[:2]:
        labels = [t.get_text() for t in ax.get_xticklabels()]
        assert all("^" not in t and "times" not in t for t in labels), labels  # no 2x10^1
    cand = originals[1]
    images = [im for ax in cand.axes for im in ax.get_images()]
    assert images and not images[0].get_cmap().name.endswith("_r")
    plt.close("all")


def test_sensitivity_and_plunge_figures(tmp_path, checked):
    from taichi_flap import studies

    case = tiny_case(tmp_path, "hawkmoth_table_4_1_V5.yaml", "sens")
    assert studies.main(["sensitivity", str(case), "--out", str(tmp_path / "sens")]) == 0
    plunge = tiny_case(tmp_path, "ol_plunge.yaml", "plunge")
    assert studies.main(["plunge", str(plunge), "--out", str(tmp_path / "plunge")]) == 0
    names = [p.name for p, _, _ in checked]
    assert {"sensitivity.png", "plunge_lift.png", "plunge_induced_flow.png"} <= set(names)


def test_sensitivity_inputs_differ_without_colour(tmp_path):
    """Nine inputs: each (marker, line style) pair is distinct, so a grey-scale print tells them apart."""
    styles = {(study_plots.MARKERS[i % len(study_plots.MARKERS)],
               str(study_plots.LINESTYLES[i % len(study_plots.LINESTYLES)])) for i in range(10)}
    assert len(styles) == 10


def test_history_columns_agree_with_the_summary(runs):
    for run in ("eval_1", "eval_2"):
        s = read_json(runs[run] / "summary.json")
        h = read_csv(runs[run] / "time_history.csv")
        mean = lambda x: (np.sum(x) - 0.5 * (x[0] + x[-1])) / (len(x) - 1)  # Eq. docs/MODEL.md 11
        rule = s["settings"]["model"]["negative_power"], s["settings"]["model"]["power_quadrature"]
        pairs = [p + "." for p in s["by_pair"]] if "by_pair" in s else [""]
        # the summary's P/W is the mean of each signed power's treatment (power_quadrature, MODEL.md 11),
        # from the CSV's signed columns (round-off of the CSV's repr)
        total = sum(treated_cycle_mean(h[p + f"power_{part}_W_per_kg"][None], *rule)[0]
                    for p in pairs for part in ("aero", "inertial"))
        assert total == pytest.approx(s["power_to_weight_W_per_kg"]["total"], rel=1e-9)
        if rule[1] == "trapezoid":  # then it is the counted total's trapezoid, too
            assert mean(h["power_total_W_per_kg"]) == pytest.approx(s["power_to_weight_W_per_kg"]["total"], rel=1e-9)
        weight = s["settings"]["insect"]["body_mass_kg"] * 9.81
        assert np.allclose(h["lift_N"], h["lift_to_weight"] * weight, rtol=1e-12)
        # chord sticks: length c/R at the station, perpendicular to the span axis
        two = "by_pair" in s
        pre = "forewing." if two else ""
        chord_over_R = (s["by_pair"]["forewing"] if two else s)["history_station_chord_over_R"]
        le = np.stack([h[f"{pre}leading_edge_75_{a}_over_R"] for a in "xyz"], axis=1)
        te = np.stack([h[f"{pre}trailing_edge_75_{a}_over_R"] for a in "xyz"], axis=1)
        assert np.allclose(np.linalg.norm(le - te, axis=1), chord_over_R, rtol=1e-12)
        tip = np.stack([h[f"{pre}tip_{a}_over_R"] for a in "xyz"], axis=1)
        assert np.allclose(np.sum((le - te) * tip, axis=1), 0.0, atol=1e-12)
        assert 0.3 < np.mean(h[pre + "downstroke"]) < 0.7  # about half the cycle is downstroke
        # alpha unwrapped: continuous (the model wraps it to [-90, 90))
        a = plots.unwrap_alpha_deg(h[pre + "alpha_75_deg"])
        assert np.max(np.abs(np.diff(a))) < 90.0
        assert np.allclose(np.mod(a - h[pre + "alpha_75_deg"] + 1e-9, 180.0), 1e-9, atol=1e-6)
        # spanwise.npz (the reference's element loads): the span sums give the engine's L/W per pair
        from taichi_flap.drivers import spanwise

        arrays = np.load(runs[run] / "spanwise.npz")
        prefixes = ["forewing.", "hindwing."] if "by_pair" in s else [""]
        total = sum(spanwise.mean_lift_to_weight(arrays, s["weight_N"], p) for p in prefixes)
        assert total == pytest.approx(s["lift_to_weight"], rel=1e-9)  # engine vs reference: round-off
        if "by_pair" in s:
            assert spanwise.mean_lift_to_weight(arrays, s["weight_N"], "hindwing.") == pytest.approx(
                s["by_pair"]["hindwing"]["lift_to_weight"], rel=1e-9)
        assert arrays[prefixes[0] + "alpha_deg_snapshots"].shape == (len(spanwise.SNAPSHOTS), 8)


def test_on_bounds():
    s = {"bounds": {"weaving_amplitude_deg": [59.4, 61.8], "flapping_offset_deg": [-30, 30],
                    "flapping_multiplier_N": [1, 2]},
         "optimum_kinematics": {"weaving_amplitude_deg": 61.8, "flapping_offset_deg": 0.0,
                                "flapping_multiplier_N": 2, "frequency_hz": 26.3}}
    assert plots.on_bounds(s) == [("forewing", "weaving_amplitude_deg", 61.8, "upper")]
    assert math.isclose(plots.unwrap_alpha_deg([89.0, -89.0])[1] - plots.unwrap_alpha_deg([89.0, -89.0])[0], 2.0)


def test_the_legend_check_catches_a_legend_over_data():
    fig, axes = plot_style.figure(1, 1)
    ax = axes[0, 0]
    x = np.linspace(0, 1, 200)
    ax.plot(x, np.full_like(x, 0.5), label="a line through the middle")
    ax.set(xlabel="x", ylabel="y", title="t")
    ax.legend(loc="center")
    with pytest.raises(AssertionError, match="legend over"):
        check_figure(fig)
    import matplotlib.pyplot as plt

    plt.close(fig)
