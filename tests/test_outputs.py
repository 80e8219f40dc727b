"""docs/OUTPUTS.md documents every column, array and summary key the CLI writes: tiny runs of every
command (evaluation and optimisation of one and two wing pairs, a sweep, the three studies, a
validate row), and each name they write is looked up in the page's tables (after the substitutions
the page states: pair names -> <pair>, parameter keys -> <parameter>, ...)."""
import json
import re

import numpy as np
import pytest

from conftest import CASES, ROOT, tiny_case
from taichi_flap.model.options import OPTIONS
from taichi_flap.runs.names import ITERATION_HISTORY, SPANWISE, SWEEP_TABLE, TIME_HISTORY
from taichi_flap.model.parameters import PARAMETER_KEYS
from taichi_flap.runs.files import read_csv

DOC = ROOT / "docs" / "OUTPUTS.md"
PAIRS = ("forewing", "hindwing")
OPTION_NAMES = {o.name for o in OPTIONS}
PARAMETER_PARENTS = {"kinematics", "optimum_kinematics", "bounds", "fixed_parameters", "conditions[]"}


def documented() -> dict:
    """{(h2, h3): set of names} from the first column of every table of OUTPUTS.md."""
    out, h2, h3 = {}, "", ""
    for line in DOC.read_text(encoding="utf-8").splitlines():
        if line.startswith("## "):
            h2, h3 = line[3:].strip(), ""
        elif line.startswith("### "):
            h3 = line[4:].strip()
        elif line.startswith("| `"):
            first = line.split("|")[1]
            names = set(re.findall(r"`([^`]+)`", first))
            out.setdefault((h2, h3), set()).update(names)
    return out


def sections(doc, *keys) -> set:
    """The names of the sections whose (h2, h3) contain all the given words."""
    names = set()
    for (h2, h3), found in doc.items():
        if all(any(k in h for h in (h2, h3)) for k in keys):
            names |= found
    return names


def covered(name: str, docs: set) -> bool:
    """Whether a normalised name is documented (exactly, by a `.*` entry above it, or with an
    optional `<pair>.` level)."""
    variants = docs | {d.replace("<pair>.", "") for d in docs}
    if name in variants:
        return True
    return any(d.endswith(".*") and (name == d[:-2] or name.startswith(d[:-1])) for d in variants)


def column_name(name: str) -> str:
    for pair in PAIRS:
        if name.startswith(pair + "."):
            name = "<pair>." + name[len(pair) + 1:]
    head, _, last = name.rpartition(".")
    if last in PARAMETER_KEYS:
        name = (head + "." if head else "") + "<parameter>"
    return name


def json_paths(x, prefix=()):
    """Every leaf path of a JSON value; list items as `[]` (each item's keys), lists of numbers as leaves."""
    if isinstance(x, dict):
        for k, v in x.items():
            yield from json_paths(v, prefix + (str(k),))
    elif isinstance(x, list) and x and all(isinstance(v, dict) for v in x):
        for v in x:
            yield from json_paths(v, prefix[:-1] + (prefix[-1] + "[]",) if prefix else ("[]",))
    else:
        yield prefix


def json_name(path: tuple) -> str:
    parts = list(path)
    for i, p in enumerate(parts):
        if p in PAIRS and i > 0:
            parts[i] = "<pair>"
        elif p in PARAMETER_KEYS and i > 0 and (parts[i - 1] in PARAMETER_PARENTS or (
                parts[i - 1] == "<pair>" and i > 1 and parts[i - 2] in PARAMETER_PARENTS)):
            parts[i] = "<parameter>"
        elif "." in p and p.split(".", 1)[0] in PAIRS:  # a flat 'forewing.key' (free_parameters)
            parts[i] = "<pair>." + ("<parameter>" if p.split(".", 1)[1] in PARAMETER_KEYS else p.split(".", 1)[1])
    if parts[:2] == ["settings", "model"] and len(parts) == 3 and parts[2] in OPTION_NAMES:
        parts[2] = "<option>"
    if parts[:2] == ["settings", "insect"] and len(parts) > 2 and parts[2] in ("wing", "hindwing", "<pair>"):
        parts[2] = "<wing>"
    if parts and parts[0] == "shape_comparison" and len(parts) > 1:
        parts[1] = "<shape>"
    return ".".join(parts)


def undocumented(names, docs) -> list:
    return sorted(n for n in set(names) if not covered(n, docs))


def summary_names(run_dir) -> list:
    s = json.loads((run_dir / "summary.json").read_text())
    return [json_name(p) for p in json_paths(s)]


@pytest.fixture(scope="module")
def doc():
    return documented()


def test_the_page_parses(doc):
    assert len(sections(doc, "Evaluation run", "time_history.csv")) > 30
    assert "<pair>.alpha_75_deg" in sections(doc, "Evaluation run", "time_history.csv")


def test_evaluation_outputs_are_documented(runs, doc):
    common = sections(doc, "keys of every run") | sections(doc, "keys of every run", "settings")
    for run in ("eval_1", "eval_2"):
        d = runs[run]
        assert undocumented(summary_names(d), common | sections(doc, "Evaluation run", "summary.json")) == []
        assert undocumented(map(column_name, read_csv(d / TIME_HISTORY)),
                            sections(doc, "Evaluation run", "time_history.csv")) == []
        assert undocumented(map(column_name, np.load(d / SPANWISE).files),
                            sections(doc, "Evaluation run", "spanwise.npz")) == []


def test_optimisation_and_sweep_outputs_are_documented(runs, doc):
    common = sections(doc, "keys of every run") | sections(doc, "keys of every run", "settings")
    evaluation = sections(doc, "Evaluation run", "summary.json")
    for run in ("opt_1", "opt_2"):
        d = runs[run]
        names = summary_names(d)
        assert undocumented(names, common | evaluation | sections(doc, "Optimisation run", "summary.json")) == []
        assert undocumented(map(column_name, read_csv(d / ITERATION_HISTORY)),
                            sections(doc, "Optimisation run", "iteration_history.csv")) == []
        record = json.loads((d / "run.json").read_text())
        assert undocumented(record, sections(doc, "Optimisation run", "run.json")) == []
    sweep = runs["sweep_2"]
    assert undocumented(summary_names(sweep), common | sections(doc, "Sweep run", "summary.json")) == []
    assert undocumented(map(column_name, read_csv(sweep / SWEEP_TABLE)), sections(doc, "Sweep run", "sweep.csv")) == []


def test_study_outputs_are_documented(tmp_path, doc):
    from taichi_flap import studies

    common = sections(doc, "keys of every run")
    sens = tmp_path / "sens"
    assert studies.main(["sensitivity", str(tiny_case(tmp_path, "hawkmoth_table_4_1_V5.yaml", "s")), "--out",
                         str(sens), "--no-figures"]) == 0
    conv = tmp_path / "conv"
    assert studies.main(["convergence", str(CASES / "hawkmoth_hover_sun_du.yaml"), "--span", "4,8",
                         "--steps", "20,40", "--out", str(conv), "--no-figures"]) == 0
    plunge = tmp_path / "plunge"
    assert studies.main(["plunge", str(tiny_case(tmp_path, "ol_plunge.yaml", "p")), "--out", str(plunge),
                         "--no-figures"]) == 0
    for d, name, table in ((sens, "sensitivity", "sensitivity.csv"), (conv, "convergence", "convergence.csv"),
                           (plunge, "plunge", "plunge.csv")):
        docs = common | sections(doc, "Studies", name)
        assert undocumented(summary_names(d), docs) == [], name
        # a study's CSV shares its quantities' names with the evaluation's history
        assert undocumented(map(column_name, read_csv(d / table)),
                            docs | sections(doc, "Evaluation run", "time_history.csv")) == [], table


def test_validate_rows_are_documented(doc):
    from taichi_flap.tools import thesis_comparison as validation

    row = validation._row("Table 4-3", "hawkmoth_table_4_1_V3.yaml", "L/W", "-", 1.05, 1.09, speed=3.0,
                          shape="tear_drop", induced=False)
    names = [json_name(("rows[]",) + p) for p in json_paths(row)] + ["kind", "resolution.span_elements",
                                                                     "resolution.time_steps"]
    assert undocumented(names, sections(doc, "validate")) == []


def test_the_check_finds_an_undocumented_name(doc):
    assert undocumented(["lift_to_weight", "no_such_column_N"], sections(doc, "Evaluation run")) == ["no_such_column_N"]
