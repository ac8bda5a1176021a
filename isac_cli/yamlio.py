"""YAML in and out through libyaml where PyYAML is built with it.

libyaml's scanner, parser and emitter under PyYAML's own safe constructor and representer give
the objects of ``yaml.safe_load`` and the text of ``yaml.safe_dump`` (tests/test_integrity.py),
3-4x faster on the large records the steps write and read (configs.yaml, inputs.yaml, run.yaml).
"""

from __future__ import annotations

import yaml

_SAFE_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
_SAFE_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)


def load_yaml(text: str):
    """``yaml.safe_load(text)`` (raises ``yaml.YAMLError``)."""
    return yaml.load(text, Loader=_SAFE_LOADER)


def dump_yaml(obj) -> str:
    """``yaml.safe_dump(obj, sort_keys=False)``."""
    return yaml.dump(obj, Dumper=_SAFE_DUMPER, sort_keys=False)
