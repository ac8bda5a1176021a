"""Campaign manifest schema (pydantic v2).

A manifest names a scene file and seeds, gives the run configuration at top level (radio,
SRS, gNB array, UEs, targets, channel, impairments, sensing, tracker) and a set of named
configurations, each a (possibly empty) override merged over the top-level values. Unknown
keys are errors everywhere.
"""

from __future__ import annotations

import copy
import re
from pathlib import Path
from typing import Any

import yaml
from pydantic import Field, ValidationError, field_validator, model_validator

from ..channel.scene import Scene
from ..config import RunConfig, Strict
from ..config.base import FieldError, Seed
from ..config.scenario import TWIN_CALIBRATION_FIELDS
from ..yamlio import SAFE_LOADER
from . import checks


class ManifestError(Exception):
    """A bad manifest: one line naming the file, field path, value and expectation."""

    def __init__(self, msg: str):
        super().__init__(" ".join(str(msg).split()))  # always one line, whatever the value held


# resource guards: a manifest is a few kB; these bound what a hostile or mistaken file can cost
MAX_FILE_BYTES = 1 << 20  # a manifest or scene file
MAX_NODES = 200_000  # YAML nodes after alias expansion (a "billion laughs" document expands to 10^9)
MAX_DEPTH = 64  # nesting of mappings and sequences
MAX_EXTENDS = 16  # length of an extends: chain
MAX_SEEDS = 10_000


NAME_RULE = "a name of letters, digits, '_', '-', '.' not starting with '.' (it names a folder under --out)"


def _check_name(v: str, loc: str = "") -> str:
    if not (re.fullmatch(r"[A-Za-z0-9_-][A-Za-z0-9_.-]{0,127}", v)):
        raise FieldError(loc, v, NAME_RULE)
    return v


class CampaignHeader(Strict):
    campaign: str
    description: str = ""
    scene: str
    seeds: list[Seed] = Field(min_length=1, max_length=MAX_SEEDS)
    configurations: dict[str, dict[str, Any] | None] = Field(min_length=1)
    profile_twins: list[str] = []
    twin_overrides: dict[str, dict[str, Any]] = {}
    notes: dict[str, str] = {}

    @field_validator("campaign")
    @classmethod
    def _campaign_name(cls, v):
        return _check_name(v)

    @field_validator("configurations")
    @classmethod
    def _names(cls, v):
        for k in v:
            _check_name(k)
        return v

    @field_validator("profile_twins")
    @classmethod
    def _known_profiles(cls, v):
        from ..config.scenario import impairment_profiles

        known = impairment_profiles()
        for j, name in enumerate(v):
            if name not in known:
                raise FieldError(str(j), name, f"an impairment profile ({', '.join(known)})")
            if name in v[:j]:  # a twin named twice would be one configuration, silently
                raise FieldError(str(j), name, "each profile once (it is already in the list)")
        return v

    @model_validator(mode="after")
    def _overrides_name_twins(self):
        for name, over in self.twin_overrides.items():
            if name not in self.profile_twins:
                raise FieldError(f"twin_overrides.{name}", name, f"a profile of profile_twins ({self.profile_twins})")
            extra = _leaf_paths(over) - set(TWIN_CALIBRATION_FIELDS)
            if extra:
                raise FieldError(f"twin_overrides.{name}", sorted(extra)[0], "a field a profile's own calibration "
                                 f"learns: one of {', '.join(TWIN_CALIBRATION_FIELDS)}")
        return self

    @field_validator("seeds")
    @classmethod
    def _distinct_seeds(cls, v):
        first: dict[int, int] = {}
        for j, s in enumerate(v):
            if s in first:
                raise FieldError(str(j), s, f"distinct seeds (seeds.{first[s]} is also {s}; a repeated seed "
                                 "would run the same noise twice)")
            first[s] = j
        return v


HEADER_KEYS = set(CampaignHeader.model_fields)


def _leaf_paths(d: dict, prefix: str = "") -> set[str]:
    out: set[str] = set()
    for k, v in d.items():
        path = f"{prefix}{k}"
        out |= _leaf_paths(v, path + ".") if isinstance(v, dict) and v else {path}
    return out


def deep_merge(base: dict, override: dict | None) -> dict:
    """Recursive dict merge; lists and scalars in ``override`` replace."""
    out = copy.deepcopy(base)
    for k, v in (override or {}).items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = deep_merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


_UNION_TAGS = {"trajectory": {"transit", "hover", "waypoints", "random"}}  # discriminated unions: pydantic puts the tag in loc


def _loc(parts) -> list[str]:
    out: list[str] = []
    for p in parts:
        p = str(p)
        if p.startswith("function-after") or (out and p in _UNION_TAGS.get(out[-1], ())):
            continue
        out.append(p)
    return out


def _has(d, parts: list[str]) -> bool:
    """Whether the nested mapping / list ``d`` states the key path ``parts``."""
    for p in parts:
        if isinstance(d, dict) and p in d:
            d = d[p]
        elif isinstance(d, list) and p.isdigit() and int(p) < len(d):
            d = d[int(p)]
        else:
            return False
    return True


def _stated_in(path: Path, parts: list[str], configuration: str | None = None) -> tuple[Path, bool]:
    """The file of ``path``'s ``extends:`` chain that states the value at ``parts`` (the top-most
    one: later files override their bases), so an error names where to edit; ``path`` itself when
    no file states it (a missing field, a default). With ``configuration``, its override (in the
    top-most file that has ``configurations``, which replace their bases' whole) is looked at first;
    the flag says the value is stated there. Called only for an error, after :func:`_resolve` has
    read the chain once without a problem."""
    chain, p = [], Path(path)
    while len(chain) <= MAX_EXTENDS:
        try:
            raw = read_yaml(p)
        except ManifestError:
            break
        if not isinstance(raw, dict):
            break
        chain.append((p, raw))
        ext = raw.get("extends")
        if not isinstance(ext, str):
            break
        p = (p.parent / ext).resolve()
    if configuration is not None:
        for f, raw in chain:
            if isinstance(raw.get("configurations"), dict):
                if _has(raw["configurations"].get(configuration), parts):
                    return f, True
                break
    for f, raw in chain:
        if _has(raw, parts):
            return f, False
    return path, configuration is not None


def _first_error(path: Path, exc: ValidationError, prefix: str = "", configuration: str | None = None,
                 chain: bool = True) -> ManifestError:
    """The first validation error as one line: file, dotted field, value found, what is expected.
    The file is the one of the ``extends:`` chain that states the value (``chain``), and the
    manifest read when that is a base."""
    e = exc.errors()[0]
    parts = _loc(e["loc"])
    value = e.get("input")
    msg = e["msg"]
    err = (e.get("ctx") or {}).get("error")
    if isinstance(err, FieldError):
        parts += [p for p in err.loc.split(".") if p]
        value, msg = err.value, err.expected
    elif e["type"] == "extra_forbidden":
        msg = "no such field (unknown key)"
    elif msg.startswith("Value error, "):
        msg = msg[len("Value error, "):]
    field = prefix + ".".join(parts) if parts else prefix.rstrip(".") or "(top level)"
    if e["type"] == "missing":  # the input is the enclosing mapping, not a value of the field
        return ManifestError(f"{path}: {field}: missing; expected: a value (the field is required)")
    shown = "{...}" if isinstance(value, dict) else repr(list(value) if isinstance(value, tuple) else value)
    if len(shown) > 120:  # a value as long as a file is not a one-line message
        shown = shown[:100] + f"... ({len(shown)} characters)"
    where, via = path, ""
    if chain and parts:
        where, in_configuration = _stated_in(path, parts, configuration)
        if where != path:  # a base's value: name that file, and the manifest that extends it
            via = f" (extended by {path})"
        if not in_configuration:  # stated outside the configuration's override: its own field
            field = ".".join(parts)
    return ManifestError(f"{where}: {field}: got {shown}; expected: {msg}{via}")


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


class _UniqueKeyLoader(SAFE_LOADER):
    """SafeLoader (libyaml's parser where PyYAML has it: ~6x faster) that refuses duplicate
    mapping keys (a duplicate configuration would win silently)."""


MERGE_TAG = "tag:yaml.org,2002:merge"


def _unique_mapping(loader, node, deep=False):
    seen = set()
    for key_node, _ in node.value:
        if key_node.tag == MERGE_TAG:  # `<<: *base`: merged by construct_mapping (explicit keys win)
            continue
        key = loader.construct_object(key_node, deep=deep)
        try:
            dup = key in seen
        except TypeError:  # a list or mapping as a key
            raise yaml.constructor.ConstructorError(None, None, f"a mapping key must be a scalar, not "
                                                    f"a {type(key).__name__}", key_node.start_mark) from None
        if dup:
            raise yaml.constructor.ConstructorError(None, None, f"duplicate key {key!r}", key_node.start_mark)
        seen.add(key)
    return loader.construct_mapping(node, deep)


def _expanded_size(root) -> tuple[int, int]:
    """(nodes after alias expansion, nesting depth) of a composed YAML document, without
    expanding it: each node's expanded size is computed once (aliases share node objects)."""
    size: dict[int, int] = {}
    depth: dict[int, int] = {}
    stack = [(root, False)]
    while stack:
        node, done = stack.pop()
        if id(node) in size:
            continue
        kids = [c for pair in node.value for c in pair] if isinstance(node, yaml.MappingNode) else \
            list(node.value) if isinstance(node, yaml.SequenceNode) else []
        if not done:
            stack.append((node, True))
            stack.extend((k, False) for k in kids if id(k) not in size)
            continue
        size[id(node)] = min(1 + sum(size[id(k)] for k in kids), MAX_NODES + 1)
        depth[id(node)] = 1 + max((depth[id(k)] for k in kids), default=0)
    return size[id(root)], depth[id(root)]


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _unique_mapping)


def read_yaml(path: Path, what: str = "manifest"):
    """Parse a YAML file; any problem is one :class:`ManifestError` line (with line and column)."""
    path = Path(path)
    if path.is_dir():
        raise ManifestError(f"{path}: (file): got a directory; expected: a YAML {what} file (this path is a directory)")
    if not path.is_file():
        got = "not a regular file" if path.exists() else "no such file"  # /dev/null, a FIFO, a socket
        raise ManifestError(f"{path}: (file): got {got}; expected: an existing YAML {what} file")
    if path.stat().st_size > MAX_FILE_BYTES:
        raise ManifestError(f"{path}: (file): got {path.stat().st_size} bytes; expected: a YAML {what} of at most "
                            f"{MAX_FILE_BYTES} bytes")
    data = path.read_bytes()
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ManifestError(f"{path}: (file): got bytes that are not UTF-8 text (byte {exc.start}: "
                            f"{data[exc.start:exc.start + 1]!r}); expected: a UTF-8 YAML {what}") from None
    if "\x00" in text:
        raise ManifestError(f"{path}: (file): got binary data (a NUL byte at offset {text.index(chr(0))}); "
                            f"expected: a UTF-8 YAML {what}")
    loader = _UniqueKeyLoader(text)
    try:
        try:
            node = loader.get_single_node()
        except RecursionError:
            raise ManifestError(f"{path}: (file): got nesting deeper than the YAML parser follows; expected: a "
                                f"{what} nested at most {MAX_DEPTH} levels") from None
        if node is not None:
            n, depth = _expanded_size(node)
            if n > MAX_NODES:
                raise ManifestError(f"{path}: (file): got a document of more than {MAX_NODES} nodes once its aliases "
                                    f"are expanded; expected: a {what} (aliases that multiply, as in a 'billion "
                                    "laughs' document, are refused)")
            if depth > MAX_DEPTH:
                raise ManifestError(f"{path}: (file): got {depth} levels of nesting; expected: a {what} nested at "
                                    f"most {MAX_DEPTH} levels")
        dup = _duplicate_key(node)
        if dup is not None:
            where, mark, first = dup
            raise ManifestError(f"{path}: {where}: got a second {where.rsplit('.', 1)[-1]!r} key at line "
                                f"{mark.line + 1}, column {mark.column + 1} (the first is at line {first.line + 1}); "
                                f"expected: unique keys (a repeated key would silently replace the first)")
        return loader.construct_document(node) if node is not None else None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        if "maximum nesting depth" in problem:  # libyaml's own limit (the Python parser recurses instead)
            raise ManifestError(f"{path}: (file): got nesting deeper than the YAML parser follows{where}; expected: "
                                f"a {what} nested at most {MAX_DEPTH} levels") from None
        raise ManifestError(f"{path}: (file): got invalid YAML{where} ({problem}); expected: a YAML {what}") from None
    finally:
        loader.dispose()


def _duplicate_key(node, path: tuple = (), seen_nodes: set | None = None):
    """(dotted path, mark, first mark) of the first repeated mapping key under ``node``, else None."""
    seen_nodes = set() if seen_nodes is None else seen_nodes
    if node is None or id(node) in seen_nodes:
        return None
    seen_nodes.add(id(node))
    if isinstance(node, yaml.MappingNode):
        keys: dict = {}
        for k, v in node.value:
            key = k.value if isinstance(k, yaml.ScalarNode) and k.tag != MERGE_TAG else None
            if key is not None:
                if key in keys:
                    return ".".join((*path, str(key))), k.start_mark, keys[key]
                keys[key] = k.start_mark
            found = _duplicate_key(v, (*path, str(key)), seen_nodes)
            if found:
                return found
    elif isinstance(node, yaml.SequenceNode):
        for i, v in enumerate(node.value):
            found = _duplicate_key(v, (*path, str(i)), seen_nodes)
            if found:
                return found
    return None


PROJECT_ROOT = Path(__file__).resolve().parents[2]  # the checkout (campaigns/, scenes/, tests/) or site-packages


def _inside(p: Path, roots: tuple[Path, ...] | None) -> bool:
    return roots is None or any(p == r or p.is_relative_to(r) for r in roots)


def _outside_error(path: Path, field: str, value: str, target: Path, roots: tuple[Path, ...]) -> ManifestError:
    """Named without reading the file: a manifest must not make isac read (and echo) any file."""
    where = " or ".join(str(r) for r in roots)
    return ManifestError(f"{path}: {field}: got {value!r} (resolves to {target}); expected: a file inside {where} "
                         "(pass --allow-outside to read files elsewhere)")


def _resolve(path: Path, chain: tuple[Path, ...] = (), roots: tuple[Path, ...] | None = None) -> dict:
    """The manifest at ``path`` with its ``extends:`` chain deep-merged (base first).

    Paths (``scene``, ``extends``) are relative to the file that states them. An extending
    manifest must name its own ``campaign``; its ``configurations`` replace the base's as a
    whole (a campaign states which configurations it runs); everything else deep-merges.
    """
    raw = read_yaml(path)
    if not isinstance(raw, dict):
        got = "an empty document" if raw is None else f"a {type(raw).__name__}"
        raise ManifestError(f"{path}: (top level): got {got}; expected: a mapping of manifest fields")
    raw = dict(raw)
    if isinstance(raw.get("scene"), str):
        raw["scene"] = str((path.parent / raw["scene"]).resolve())
    ext = raw.pop("extends", None)
    if ext is None:
        return raw
    if not isinstance(ext, str):
        raise ManifestError(f"{path}: extends: got {ext!r}; expected: the path of a base manifest")
    base_path = (path.parent / ext).resolve()
    if not _inside(base_path, roots):
        raise _outside_error(path, "extends", ext, base_path, roots)
    if len(chain) >= MAX_EXTENDS:
        raise ManifestError(f"{path}: extends: got a chain of more than {MAX_EXTENDS} manifests; expected: at most "
                            f"{MAX_EXTENDS} (a base of a base of ...)")
    if base_path in chain or base_path == path.resolve():
        cycle = " -> ".join(p.name for p in (*chain, path.resolve(), base_path))
        raise ManifestError(f"{path}: extends: got {ext!r}; expected: no cycle ({cycle})")
    if base_path.is_dir():
        raise ManifestError(f"{path}: extends: got {ext!r}; expected: a manifest file (that is a directory)")
    if not base_path.is_file():
        raise ManifestError(f"{path}: extends: got {ext!r}; expected: an existing manifest (looked for {base_path})")
    base = _resolve(base_path, (*chain, path.resolve()), roots)
    if "campaign" not in raw:
        raise ManifestError(f"{path}: campaign: missing; expected: an extending manifest to name its own campaign")
    merged = deep_merge(base, {k: v for k, v in raw.items() if k != "configurations"})
    if "configurations" in raw:
        merged["configurations"] = raw["configurations"]
    return merged


def check_registries(cfg: RunConfig, path: Path, prefix: str) -> None:
    """Names a manifest picks (tracer, CFAR detector, metric families) must be registered."""
    from ..channel.tracer import TRACERS
    from ..phy.cfar import DETECTORS
    from ..plugins import METRIC_FAMILIES, FamilyError, families

    try:
        families()  # the declared family names (no family module is imported)
    except FamilyError as exc:
        raise ManifestError(f"{path}: {exc}") from None

    checks_ = [("channel.tracer", cfg.channel.tracer, TRACERS), ("sensing.cfar.kind", cfg.sensing.cfar.kind, DETECTORS)]
    checks_ += [(f"metrics.families.{i}", f, METRIC_FAMILIES) for i, f in enumerate(cfg.metrics.families)]
    for field, name, reg in checks_:
        if name not in reg:
            raise ManifestError(f"{path}: {prefix}{field}: got {name!r}; expected one of {reg.names()}")
    if cfg.channel.tracer == "sionna":
        from ..channel.sionna_backend import available

        ok, why = available()
        if not ok:
            raise ManifestError(f"{path}: {prefix}channel.tracer: got 'sionna'; expected an installed backend ({why})")


def _check_configs(path: Path, body: RunConfig, configs: dict[str, RunConfig], scene: Scene,
                   memory_bytes: float | None = None) -> None:
    """Semantic and feasibility checks (:mod:`isac_cli.campaign.checks`) of every configuration.

    A problem the top-level values already have is reported at its top-level field; one the
    configuration's override brings is reported under ``configurations.<name>.``.
    """
    body_issues = None
    for name, cfg in configs.items():
        issues = checks.config_issues(cfg, scene, memory_bytes)
        if not issues:
            continue
        if body_issues is None:
            body_issues = checks.config_issues(body, scene, memory_bytes) if body != cfg else issues
        first = issues[0]
        base = next((b for b in body_issues if b.field == first.field), None)
        raise ManifestError(base.line(path) if base is not None else first.line(path, f"configurations.{name}."))


def _with_twins(path: Path, header: CampaignHeader, body: dict) -> CampaignHeader:
    """The header with each configuration's *profile twin* appended, for every profile of
    ``profile_twins``: ``<name>_<profile>`` is ``<name>`` with ``impairments: {profile: <profile>}``
    merged over it (so a configuration's explicit impairment values still override the profile's,
    and :func:`~isac_cli.report.macros.profile_twin` finds it only when it states none). A
    configuration already under the profile gets no twin; a twin name the manifest states itself
    is an error (one source per configuration). ``twin_overrides: {<profile>: {...}}`` is merged
    over each twin of that profile last; it may set only :data:`TWIN_CALIBRATION_FIELDS`, values a
    receiver's own calibration learns (the CFAR offset learned on the profile's own target-absent
    seeds, as the paper's two-step procedure does for the ideal receiver).
    """
    if not header.profile_twins:
        return header
    confs = dict(header.configurations)
    for prof in header.profile_twins:
        for name, override in header.configurations.items():
            merged = deep_merge(body, override)
            if str((merged.get("impairments") or {}).get("profile", "ideal")) == prof:
                continue
            twin = f"{name}_{prof}"
            if twin in header.configurations:
                raise ManifestError(f"{path}: configurations.{twin}: got a stated configuration; expected: no "
                                    f"configuration of that name (profile_twins: [{prof}] generates it from {name})")
            confs[twin] = deep_merge(deep_merge(override or {}, {"impairments": {"profile": prof}}),
                                     header.twin_overrides.get(prof, {}))
    return header.model_copy(update={"configurations": confs})


def load_campaign(path: str | Path, memory_bytes: float | None = None, allow_outside: bool = False) -> Campaign:
    """Read, resolve (``extends:``) and validate a manifest; raise :class:`ManifestError` on any problem.

    ``memory_bytes``: physical memory the feasibility check assumes (default: this machine's;
    0 skips it). ``extends:`` and ``scene:`` must resolve inside the manifest's own folder or the
    project tree (:data:`PROJECT_ROOT`) unless ``allow_outside``: a manifest from elsewhere
    cannot make isac read, and quote in an error, an arbitrary file.
    """
    path = Path(path)
    roots = None if allow_outside else (path.resolve().parent, PROJECT_ROOT)
    raw = _resolve(path, roots=roots)
    head = {k: v for k, v in raw.items() if k in HEADER_KEYS}
    body = {k: v for k, v in raw.items() if k not in HEADER_KEYS}
    try:
        header = CampaignHeader.model_validate(head)
    except ValidationError as exc:
        raise _first_error(path, exc) from None
    header = _with_twins(path, header, {k: v for k, v in raw.items() if k not in HEADER_KEYS})
    scene_path = Path(header.scene)
    if not _inside(scene_path.resolve(), roots):
        raise _outside_error(path, "scene", header.scene, scene_path.resolve(), roots)
    if scene_path.is_dir():
        raise ManifestError(f"{path}: scene: got {header.scene!r}; expected: a scene file (that is a directory)")
    if not scene_path.is_file():
        raise ManifestError(f"{path}: scene: got {header.scene!r}; expected: an existing scene file")
    # a scene problem names the manifest, its scene field, then the scene file's own line
    try:
        scene_raw = read_yaml(scene_path, "scene")
        if not isinstance(scene_raw, dict):
            got = "an empty document" if scene_raw is None else f"a {type(scene_raw).__name__}"
            raise ManifestError(f"{scene_path}: (top level): got {got}; expected: a mapping of scene fields")
        try:
            scene = Scene.model_validate(scene_raw)
        except ValidationError as exc:
            raise _first_error(scene_path, exc, chain=False) from None
        for issue in checks.scene_issues(scene):
            raise ManifestError(issue.line(scene_path))
    except ManifestError as exc:
        raise ManifestError(f"{path}: scene: {exc}") from None
    try:
        body_cfg = RunConfig.model_validate(body)
    except ValidationError as exc:
        raise _first_error(path, exc) from None
    configs = {}
    for name, override in header.configurations.items():
        try:
            configs[name] = RunConfig.model_validate(deep_merge(body, override))
        except ValidationError as exc:
            raise _first_error(path, exc, prefix=f"configurations.{name}.", configuration=name) from None
        check_registries(configs[name], path, "" if not override else f"configurations.{name}.")
    _check_configs(path, body_cfg, configs, scene, memory_bytes)
    return Campaign(path, header, scene, scene_path, configs, raw)
