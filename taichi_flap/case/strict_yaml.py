"""A strict YAML reader for case files: plain data only, each key once, no deeper than a case needs.

PyYAML's safe loader already refuses `!!python/...` tags. On top of it this loader refuses what a
case file never needs and a hostile or careless one can abuse:
- aliases and anchors (`&a`, `*a`): alias expansion ("billion laughs") grows a 1 KB file to
  gigabytes, and a recursive alias builds a cyclic structure;
- duplicate keys: PyYAML keeps the last silently (`frequency_hz: 26.3` then `5.0` ran at 5 Hz);
- merge keys (`<<:`) and keys that are not plain scalars;
- nesting deeper than the case schema needs (`MAX_DEPTH`): 500 nested `[` gave a RecursionError;
- files larger than `MAX_BYTES`, and scalars PyYAML cannot convert (an integer of 5000 digits).
Every refusal is a `StrictYAMLError` with the line and the dotted key where it happened, so the
caller can report it in one line naming the file.
"""
from __future__ import annotations

import os

import yaml
from yaml.events import AliasEvent, MappingStartEvent, ScalarEvent, SequenceStartEvent
from yaml.nodes import MappingNode, ScalarNode

# The deepest collections a case needs: a two-pair optimisation over Fourier coefficients, with
# bounds per coefficient: top level (1) > optimise (2) > parameters (3) > forewing (4) >
# pitching_angle_deg (5) > amplitude list (6) > [lower, upper] (7). (14 parameters: 5 levels;
# insect > wing > chord_table > span list: 5; an inline time-series table: 5.)
MAX_DEPTH = 7
# The bundled cases are 2-4 KB; a chord table of a thousand stations is ~20 KB.
MAX_BYTES = 1_000_000
MERGE_TAG = "tag:yaml.org,2002:merge"


class StrictYAMLError(Exception):
    """A refused input: `line` (1-based, or None), `key` (dotted path, or None), `message`."""

    def __init__(self, message, line=None, key=None):
        self.message, self.line, self.key = message, line, key
        super().__init__(message)


def one_line(text: str, limit: int = 800) -> str:
    """A message on one line, at most about `limit` characters (long values are elided)."""
    text = " ".join(str(text).split())
    return text if len(text) <= limit else text[:limit - 200] + " ... " + text[-190:]


class _StrictLoader(yaml.SafeLoader):
    def __init__(self, stream):
        super().__init__(stream)
        self._keys = []  # the dotted path of the node being composed
        self._depth = 0  # lists and mappings open around it

    def _refuse(self, event, message):
        line = event.start_mark.line + 1
        key = "".join(k if k.startswith("[") or not i else "." + k for i, k in enumerate(self._keys))
        raise StrictYAMLError(f"line {line}: {message}", line, key or None)

    def compose_node(self, parent, index):
        event = self.peek_event()
        pushed = isinstance(index, int) or (isinstance(parent, MappingNode) and isinstance(index, ScalarNode))
        if pushed:  # a list item or a key's value
            self._keys.append(f"[{index}]" if isinstance(index, int) else str(index.value))
        if isinstance(parent, MappingNode) and index is None and not isinstance(event, ScalarEvent):
            self._refuse(event, "a key must be a plain name, not a list or mapping")
        if isinstance(index, ScalarNode) and index.tag == MERGE_TAG:
            self._refuse(event, "merge keys '<<' are not allowed in a case file")
        if isinstance(index, ScalarNode):
            for earlier, _ in parent.value:
                if earlier.tag == index.tag and earlier.value == index.value:
                    self._refuse(index, f"duplicate key (first given at line {earlier.start_mark.line + 1}): "
                                        "give each key once")
        if isinstance(event, AliasEvent) or event.anchor is not None:
            self._refuse(event, f"{'alias *' if isinstance(event, AliasEvent) else 'anchor &'}{event.anchor}: "
                                "aliases and anchors are not allowed in a case file (write the value out)")
        collection = isinstance(event, (MappingStartEvent, SequenceStartEvent))
        self._depth += collection
        if self._depth > MAX_DEPTH:
            self._refuse(event, f"nested deeper than a case file needs ({MAX_DEPTH} levels of lists and mappings)")
        node = super().compose_node(parent, index)
        self._depth -= collection
        if pushed:
            self._keys.pop()
        return node


def load(text: str):
    """Parse YAML text strictly; raises StrictYAMLError or yaml.YAMLError."""
    if len(text) > MAX_BYTES:
        raise StrictYAMLError(f"the file has {len(text)} characters, more than any case needs "
                              f"(limit {MAX_BYTES})")
    loader = _StrictLoader(text)
    try:
        return loader.get_single_data()
    except (ValueError, OverflowError, RecursionError, MemoryError) as exc:
        # e.g. an integer beyond Python's 4300-digit conversion limit
        raise StrictYAMLError(f"a value cannot be read: {one_line(exc, 200)}") from None
    finally:
        loader.dispose()


def read(path):
    """Read and strictly parse a YAML file (size checked before reading it whole)."""
    size = os.path.getsize(path)
    if size > MAX_BYTES:
        raise StrictYAMLError(f"the file is {size} bytes, larger than any case needs (limit {MAX_BYTES})")
    with open(path, encoding="utf-8") as fh:
        return load(fh.read())
