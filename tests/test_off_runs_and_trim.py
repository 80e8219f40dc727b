"""Issue 20, item 5: an `induced_flow: off` run's time history is its own, and the evaluation's trim
warning names what is off trim (a sink, excess lift, excess or missing thrust) with its figure."""
from dataclasses import replace

import numpy as np
import pytest

from taichi_flap.runs import warnings as checks
from taichi_flap import model
from taichi_flap.case import load_case
from taichi_flap.drivers.evaluation import run_evaluation
from taichi_flap.runs.files import read_csv, read_json
from conftest import CASES


def _summary(lw, tw, speed, drag=0.0):
    return {"lift_to_weight": lw, "thrust_to_weight": tw, "body_drag_to_weight": drag,
            "settings": {"flight": {"speed_m_s": speed}}}


def messages(summary):
    return [w["message"] for w in checks.evaluation_warnings(summary) if w["code"] == "not_trimmed"]


def test_trim_warning_wording_and_coverage():
    assert messages(_summary(1.0, 0.0, 0.0)) == []
    (short,) = messages(_summary(0.74, 0.0, 0.0))
    assert "do not carry the weight" in short and "0.260" in short and "sinks" in short
    (lift,) = messages(_summary(1.58, 0.0, 0.0))  # the L/W 1.58 was called "do not carry the weight"
    assert "excess lift" in lift and "0.580" in lift and "carry" not in lift
    (thrust,) = messages(_summary(1.0, 1.17, 5.0))  # the T/W +1.17 in level flight, never flagged
    assert "excess thrust" in thrust and "1.170" in thrust and "accelerates" in thrust
    assert messages(_summary(1.0, 0.25, 5.0, drag=0.2)) == []  # T/W = D/W within 0.1: trimmed
    (slow,) = messages(_summary(1.0, 0.0, 5.0, drag=0.2))
    assert "below the body drag" in slow and "decelerates" in slow
    (back,) = messages(_summary(1.0, -0.3, 5.0))
    assert "pull the insect back" in back
    (hover,) = messages(_summary(1.0, 0.3, 0.0))
    assert "net horizontal force" in hover
    assert len(messages(_summary(1.5, 1.2, 5.0))) == 2  # each excess with its own figure


def test_off_run_history_is_its_own(engine, tmp_path):
    """An induced_flow: off run: the unsuffixed time_history.csv columns are the run's (off) values,
    whose cycle mean is the summary's L/W (rel 1e-9: the CSV's round-off), equal to `_no_induction`."""
    case = load_case(CASES / "hawkmoth_table_4_1_V3.yaml").with_options(induced_flow="off")
    case = replace(case, resolution=model.Resolution(8, 60))
    summary = run_evaluation(case, tmp_path / "run", engine, figures=False)
    h = read_csv(tmp_path / "run" / "time_history.csv")
    mean = lambda x: (np.sum(x) - 0.5 * (x[0] + x[-1])) / (len(x) - 1)  # docs/MODEL.md 11
    assert mean(h["lift_to_weight"]) == pytest.approx(summary["lift_to_weight"], rel=1e-9)
    assert np.array_equal(h["lift_to_weight"], h["lift_to_weight_no_induction"])
    assert mean(h["thrust_to_weight"]) == pytest.approx(summary["thrust_to_weight"], rel=1e-9, abs=1e-12)
    assert read_json(tmp_path / "run" / "summary.json")["induced_flow"] == "off"
