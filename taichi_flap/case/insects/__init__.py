"""The insect library: published morphologies and coefficients, each with its source.

A case names an insect instead of writing its `insect:` section, and may override any key:

    insect: fruit_fly                       # the library's record as it is
    insect:
      base: fruit_fly                       # the record, with these keys replaced
      body_mass_mg: 1.0
      wing: {span_mm: 2.5}

Every record (`<name>.yaml` beside this module) holds the `insect:` section in case units, a
source for each measured value (`sources:`) and, under `borrowed:`, every value that is not the
insect's own but another insect's (the thesis's hawk moth or dragonfly) or a rule taken from one;
loading a case prints a notice for each borrowed value it keeps (`notices`).
"""
from __future__ import annotations

import copy
from functools import lru_cache
from pathlib import Path


HERE = Path(__file__).resolve().parent
BASE_KEY = "base"


def available() -> tuple:
    """Names of the insects in the library."""
    return tuple(sorted(p.stem for p in HERE.glob("*.yaml")))


@lru_cache(maxsize=None)
def _record(name):
    if name not in available():  # library names only: never a path (relative, absolute, '..')
        raise KeyError(name)
    from ..strict_yaml import read  # the case files' strict reader: no aliases, duplicate keys, bombs

    return read(HERE / f"{name}.yaml")


def record(name) -> dict:
    """The library's record `name` (a name of `available()`, never a path): name, species,
    description, sources, borrowed, insect."""
    if not isinstance(name, str):
        raise KeyError(f"must be the name of a library insect ({', '.join(available())}), got "
                       f"{type(name).__name__} {str(name)[:80]!r}")
    try:
        return copy.deepcopy(_record(name))
    except KeyError:
        import difflib

        near = difflib.get_close_matches(str(name), available(), n=1)
        hint = f" (did you mean '{near[0]}'?)" if near else ""
        path = " (library names only, not paths)" if any(c in name for c in "/\\.") else ""
        raise KeyError(f"no insect '{name[:120]}' in the library{path}{hint}; available: "
                       f"{', '.join(available())}") from None


def _flat(mapping, prefix=""):
    out = {}
    for k, v in mapping.items():
        if isinstance(v, dict):
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def _merge(base, overrides):
    out = copy.deepcopy(base)
    for k, v in overrides.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = _merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def resolve(section):
    """A case's `insect:` value -> (the full `insect:` mapping, notices).

    `section` is a library name, a mapping with `base: <name>` and overrides, or a mapping
    without `base` (returned as it is, no notices). The notices name each borrowed value the
    result keeps (an overridden value is the user's own and gives none)."""
    if isinstance(section, str):
        section = {BASE_KEY: section}
    if not isinstance(section, dict) or BASE_KEY not in section:
        return section, []
    overrides = {k: v for k, v in section.items() if k != BASE_KEY}
    rec = record(section[BASE_KEY])
    merged = _merge(rec["insect"], overrides)
    given = _flat(overrides)
    notices = [f"insect '{rec['name']}': {key} = {_flat(merged).get(key)!r} is borrowed: {why}"
               for key, why in rec.get("borrowed", {}).items()
               if key not in given and key in _flat(merged)]
    return merged, notices


def source_table() -> str:
    """Markdown: every insect, its values and the source of each (docs/CASES.md)."""
    lines = []
    for name in available():
        rec = record(name)
        lines += [f"### `{name}`: {rec['species']}", "", rec["description"].strip(), "",
                  "| key | value | source |", "|---|---|---|"]
        for key, value in _flat(rec["insect"]).items():
            src = rec.get("sources", {}).get(key)
            why = rec.get("borrowed", {}).get(key)
            lines.append(f"| `{key}` | {value:g} | {src or ('borrowed: ' + why if why else 'chosen')} |"
                         if isinstance(value, float) else
                         f"| `{key}` | {value} | {src or ('borrowed: ' + why if why else 'the model default')} |")
        lines.append("")
    return "\n".join(lines)
