"""The insect library (taichi_flap/case/insects/): sources, overrides, notices."""
import pytest
import yaml

from taichi_flap.case import insects
from conftest import CASES


def test_every_value_has_a_source_or_says_it_is_borrowed():
    assert {"hawkmoth", "dragonfly", "wang_russell_dragonfly", "fruit_fly"} <= set(insects.available())
    for name in insects.available():
        rec = insects.record(name)
        assert rec["name"] == name and rec["species"] and rec["description"]
        flat = insects._flat(rec["insect"])
        for key in flat:
            if key.endswith("shape"):
                continue
            assert (key in rec.get("sources", {})) != (key in rec.get("borrowed", {})), (name, key)
        for key in list(rec.get("sources", {})) + list(rec.get("borrowed", {})):
            assert key in flat, (name, key)  # no source for a value that is not there


@pytest.mark.parametrize("case", sorted(p.name for p in CASES.glob("*.yaml")))
def test_bundled_cases_name_their_insect_from_the_library(case):
    """The morphology is written once, in the library: a bundled case names its insect (`insect: name`,
    or `base: name` with a body added; issue 18). The thesis's insects are those of Tables 5-1, 5-2
    and 3-4, which the library records cite; ol_plunge.yaml (a 2-D plunging plate of chord 1 m) is no
    insect of the library and keeps its own section."""
    section = yaml.safe_load((CASES / case).read_text())["insect"]
    if case == "ol_plunge.yaml":
        assert isinstance(section, dict) and "base" not in section
        return
    name = section if isinstance(section, str) else section["base"]
    assert name in insects.available()
    if isinstance(section, dict):
        # the optimisation cases add a body for its parasite drag: an estimate (docs/MODEL.md section 14),
        # not part of the thesis's morphology, so the library's records leave it out
        assert set(section) <= {"base", "body"}, section


def test_overrides_replace_key_by_key_and_silence_their_notice():
    merged, notices = insects.resolve({"base": "fruit_fly", "body_mass_mg": 1.0, "wing": {"viscous_torque_mu1": 0.3}})
    assert merged["body_mass_mg"] == 1.0 and merged["wing"]["viscous_torque_mu1"] == 0.3
    assert merged["wing"]["span_mm"] == 2.41  # kept from the record
    assert any("wing.mass_mg" in n and "borrowed" in n for n in notices)
    assert not any("viscous_torque_mu1" in n for n in notices)
    plain = {"body_mass_mg": 2.0, "wing": {"span_mm": 3.0}}
    assert insects.resolve(plain) == (plain, [])
    assert insects.resolve("hawkmoth")[0] == insects.record("hawkmoth")["insect"]


def test_unknown_insect_suggests_the_near_name():
    with pytest.raises(KeyError, match="did you mean 'fruit_fly'"):
        insects.resolve("fruitfly")


def test_source_table_lists_every_insect():
    table = insects.source_table()
    for name in insects.available():
        assert f"`{name}`" in table
    assert "Barton et al. 2005" in table and "borrowed:" in table
