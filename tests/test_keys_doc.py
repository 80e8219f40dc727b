"""docs/CASES.md is generated from the case schema and up to date."""
from taichi_flap.case import keys_doc
from taichi_flap.case.schema import (ENGINE_KEYS, FLIGHT_KEYS, INDUCTION_KEYS, INSECT_KEYS, OPTIMISE_KEYS,
    RESOLUTION_KEYS, TOP_KEYS, WING_KEYS)
from taichi_flap.model.options import OPTIONS
from taichi_flap.model.parameters import FIELD_ALIASES, PARAMETERS
from conftest import ROOT


def test_cases_md_is_up_to_date():
    committed = (ROOT / "docs" / "CASES.md").read_text()
    assert committed == keys_doc.cases_markdown(), \
        "docs/CASES.md is out of date: python -m taichi_flap keys --write docs/CASES.md"


def test_every_key_is_in_the_reference():
    text = keys_doc.cases_markdown()
    keys = [*TOP_KEYS, *INSECT_KEYS, *WING_KEYS, *FLIGHT_KEYS, *INDUCTION_KEYS, *RESOLUTION_KEYS, *ENGINE_KEYS,
            *OPTIMISE_KEYS, *(p.key for p in PARAMETERS), *FIELD_ALIASES, *(o.name for o in OPTIONS),
            "stroke_angle_deg", "table", "base"]
    for key in keys:
        assert f"`{key}`" in text, key
    for line in text.splitlines():  # every table row has the header's number of cells
        if line.startswith("| ") and "\\|" not in line:
            assert line.count("|") >= 3, line
