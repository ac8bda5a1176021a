"""Campaign manifest schema (pydantic v2).

A manifest names a scene file and seeds, gives the run configuration at top level (radio,
SRS, gNB array, UEs, targets, channel, impairments, sensing, tracker) and a set of named
configurations, each a (possibly empty) override merged over the top-level values. Unknown
keys are errors everywhere.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import yaml
from pydantic import Field, ValidationError, field_validator

from ..channel.scene import Scene
from ..config import RunConfig, Strict


class ManifestError(Exception):
    """A bad manifest: one line naming the file, field path, value and expectation."""


class CampaignHeader(Strict):
    campaign: str = Field(pattern=r"^[A-Za-z0-9_.-]+$")
    description: str = ""
    scene: str
    seeds: list[int] = Field(min_length=1)
    configurations: dict[str, dict[str, Any] | None] = Field(min_length=1)
    notes: dict[str, str] = {}

    @field_validator("configurations")
    @classmethod
    def _names(cls, v):
        import re

        for k in v:
            if not re.fullmatch(r"[A-Za-z0-9_.-]+", k):
                raise ValueError(f"configuration name {k!r} must be [A-Za-z0-9_.-]+")
        return v


HEADER_KEYS = set(CampaignHeader.model_fields)


def deep_merge(base: dict, override: dict | None) -> dict:
    """Recursive dict merge; lists and scalars in ``override`` replace."""
    out = copy.deepcopy(base)
    for k, v in (override or {}).items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = deep_merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def _first_error(path: Path, exc: ValidationError, prefix: str = "") -> ManifestError:
    e = exc.errors()[0]
    loc = ".".join(str(p) for p in e["loc"] if not str(p).startswith("function-after"))
    field = prefix + loc if loc else prefix.rstrip(".") or "(top level)"
    value = e.get("input")
    if isinstance(value, dict):
        value = "{...}"
    msg = e["msg"]
    if e["type"] == "extra_forbidden":
        msg = "no such field (unknown key)"
    return ManifestError(f"{path}: {field}: got {value!r}; expected: {msg}")


class Campaign:
    """A validated manifest: header, scene and one RunConfig per configuration."""

    def __init__(self, path: Path, header: CampaignHeader, scene: Scene, scene_path: Path,
                 configs: dict[str, RunConfig], raw: dict):
        # raw: the resolved manifest (extends merged, paths absolute), what ``validate --show`` prints
        self.path, self.header, self.scene, self.scene_path = path, header, scene, scene_path
        self.configs, self.raw = configs, raw

    @property
    def name(self) -> str:
        return self.header.campaign

    def runs(self):
        """(configuration, seed) pairs, configurations in manifest order."""
        return [(c, s) for c in self.configs for s in self.header.seeds]


class _UniqueKeyLoader(yaml.SafeLoader):
    """SafeLoader that refuses duplicate mapping keys (a duplicate configuration would win silently)."""


def _unique_mapping(loader, node, deep=False):
    seen = set()
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if key in seen:
            raise yaml.constructor.ConstructorError(None, None, f"duplicate key {key!r}", key_node.start_mark)
        seen.add(key)
    return loader.construct_mapping(node, deep)


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _unique_mapping)


def read_yaml(path: Path, what: str = "manifest"):
    """Parse a YAML file; any problem is one :class:`ManifestError` line (with line and column)."""
    path = Path(path)
    if path.is_dir():
        raise ManifestError(f"{path}: is a directory; expected a {what} file")
    if not path.is_file():
        raise ManifestError(f"{path}: file not found")
    data = path.read_bytes()
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ManifestError(f"{path}: not UTF-8 text (byte {exc.start}); expected a YAML {what}") from None
    if "\x00" in text:
        raise ManifestError(f"{path}: binary data (NUL byte); expected a YAML {what}")
    try:
        return yaml.load(text, Loader=_UniqueKeyLoader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ManifestError(f"{path}: not valid YAML{where}: {problem}") from None


def _resolve(path: Path, chain: tuple[Path, ...] = ()) -> dict:
    """The manifest at ``path`` with its ``extends:`` chain deep-merged (base first).

    Paths (``scene``, ``extends``) are relative to the file that states them. An extending
    manifest must name its own ``campaign``; its ``configurations`` replace the base's as a
    whole (a campaign states which configurations it runs); everything else deep-merges.
    """
    raw = read_yaml(path)
    if not isinstance(raw, dict):
        raise ManifestError(f"{path}: (top level): got {type(raw).__name__}; expected a mapping")
    raw = dict(raw)
    if isinstance(raw.get("scene"), str):
        raw["scene"] = str((path.parent / raw["scene"]).resolve())
    ext = raw.pop("extends", None)
    if ext is None:
        return raw
    if not isinstance(ext, str):
        raise ManifestError(f"{path}: extends: got {ext!r}; expected the path of a base manifest")
    base_path = (path.parent / ext).resolve()
    if base_path in chain or base_path == path.resolve():
        cycle = " -> ".join(p.name for p in (*chain, path.resolve(), base_path))
        raise ManifestError(f"{path}: extends: got {ext!r}; expected no cycle ({cycle})")
    if not base_path.is_file():
        raise ManifestError(f"{path}: extends: got {ext!r}; expected an existing manifest (looked for {base_path})")
    base = _resolve(base_path, (*chain, path.resolve()))
    if "campaign" not in raw:
        raise ManifestError(f"{path}: campaign: missing; expected an extending manifest to name its own campaign")
    merged = deep_merge(base, {k: v for k, v in raw.items() if k != "configurations"})
    if "configurations" in raw:
        merged["configurations"] = raw["configurations"]
    return merged


def check_registries(cfg: RunConfig, path: Path, prefix: str) -> None:
    """Names a manifest picks (tracer, CFAR detector, metric families) must be registered."""
    from ..channel.tracer import TRACERS
    from ..metrics.registry import METRIC_FAMILIES
    from ..phy.cfar import DETECTORS

    checks = [("channel.tracer", cfg.channel.tracer, TRACERS), ("sensing.cfar.kind", cfg.sensing.cfar.kind, DETECTORS)]
    checks += [(f"metrics.families.{i}", f, METRIC_FAMILIES) for i, f in enumerate(cfg.metrics.families)]
    for field, name, reg in checks:
        if name not in reg:
            raise ManifestError(f"{path}: {prefix}{field}: got {name!r}; expected one of {reg.names()}")
    if cfg.channel.tracer == "sionna":
        from ..channel.sionna_backend import available

        ok, why = available()
        if not ok:
            raise ManifestError(f"{path}: {prefix}channel.tracer: got 'sionna'; expected an installed backend ({why})")


def load_campaign(path: str | Path) -> Campaign:
    """Read, resolve (``extends:``) and validate a manifest; raise :class:`ManifestError` on any problem."""
    path = Path(path)
    raw = _resolve(path)
    head = {k: v for k, v in raw.items() if k in HEADER_KEYS}
    body = {k: v for k, v in raw.items() if k not in HEADER_KEYS}
    try:
        header = CampaignHeader.model_validate(head)
    except ValidationError as exc:
        raise _first_error(path, exc) from None
    scene_path = Path(header.scene)
    if not scene_path.is_file():
        raise ManifestError(f"{path}: scene: got {header.scene!r}; expected an existing scene file")
    scene_raw = read_yaml(scene_path, "scene")
    try:
        scene = Scene.model_validate(scene_raw)
    except ValidationError as exc:
        raise _first_error(scene_path, exc) from None
    try:
        RunConfig.model_validate(body)
    except ValidationError as exc:
        raise _first_error(path, exc) from None
    configs = {}
    for name, override in header.configurations.items():
        try:
            configs[name] = RunConfig.model_validate(deep_merge(body, override))
        except ValidationError as exc:
            raise _first_error(path, exc, prefix=f"configurations.{name}.") from None
        check_registries(configs[name], path, "" if not override else f"configurations.{name}.")
    return Campaign(path, header, scene, scene_path, configs, raw)
