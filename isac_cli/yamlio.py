"""YAML in and out through libyaml where PyYAML is built with it.

libyaml's scanner, parser and emitter under PyYAML's own safe constructor and representer give
the objects of ``yaml.safe_load`` and, for every record the steps write, the text of
``yaml.safe_dump`` (tests/test_integrity.py), 3-4x faster on the large ones (configs.yaml,
inputs.yaml, run.yaml). The two emitters break a double-quoted scalar longer than the line
differently (non-ASCII, control characters); both read back to the same value, and the records'
digests hash objects, not text. The two scanners differ on some malformed input (a tab after
``key:`` is accepted by libyaml only).
"""

from __future__ import annotations

import yaml

SAFE_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
SAFE_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)


def load_yaml(text: str):
    """``yaml.safe_load(text)`` (raises ``yaml.YAMLError``)."""
    return yaml.load(text, Loader=SAFE_LOADER)


def dump_yaml(obj) -> str:
    """``yaml.safe_dump(obj, sort_keys=False)``."""
    return yaml.dump(obj, Dumper=SAFE_DUMPER, sort_keys=False)
