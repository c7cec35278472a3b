"""Load presets / YAML files with single-parent ``extends:`` and ``--set`` overrides.

Validation collects *all* errors; each names its dotted path, the file (or ``--set``) the value
came from and, for unknown keys, the allowed ones.
"""

from __future__ import annotations

import copy
import os
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ValidationError

from ..errors import ConfigError
from .schema import PanovlnConfig

PRESET_SUFFIX = ".yaml"
NON_PRESET_DIRS = ("prompts", "paper")  # data files shipped beside the presets, not presets


def presets_root() -> Path:
    """The shipped ``configs/`` folder: inside the wheel, or the repo root for editable installs."""
    try:
        packaged = Path(str(resources.files("panovln_cli") / "configs"))
        if packaged.is_dir():
            return packaged
    except (ModuleNotFoundError, TypeError):  # pragma: no cover
        pass
    repo = Path(__file__).resolve().parents[3] / "configs"
    if repo.is_dir():
        return repo
    raise ConfigError("the shipped presets folder 'configs/' was not found",
                      fix="reinstall panovln (pip install -e .) so configs/ ships with the package")


@dataclass(frozen=True)
class PresetInfo:
    name: str
    path: Path
    description: str


def list_presets() -> list[PresetInfo]:
    root = presets_root()
    out = []
    for p in sorted(root.rglob(f"*{PRESET_SUFFIX}")):
        rel = p.relative_to(root).with_suffix("").as_posix()
        if rel.split("/")[0] in NON_PRESET_DIRS:
            continue
        try:
            data = yaml.safe_load(p.read_text()) or {}
        except yaml.YAMLError:
            data = {}
        out.append(PresetInfo(rel, p, str(data.get("description", "")).strip()))
    return out


def preset_name(path: str | Path) -> str:
    """A file's derived ``name``: a shipped preset's path under ``configs/`` without ``.yaml``
    (``smoke/eval-ablation``, ``base/cpu``), the file stem of any other YAML file."""
    path = Path(path).resolve()
    try:
        return path.relative_to(presets_root().resolve()).with_suffix("").as_posix()
    except (ValueError, ConfigError):
        return path.stem


def _is_shipped(path: str | Path) -> bool:
    try:
        Path(path).resolve().relative_to(presets_root().resolve())
        return True
    except (ValueError, ConfigError):
        return False


def resolve_preset_path(ref: str, *, relative_to: Path | None = None) -> Path:
    """A preset name (``smoke/eval``, or a unique basename such as ``eval``) or a YAML path."""
    cand = Path(os.path.expanduser(ref))
    if relative_to is not None and not cand.is_absolute():
        local = relative_to.parent / cand
        if local.is_file():
            return local
    if cand.is_file():
        return cand
    root = presets_root()
    name = ref[: -len(PRESET_SUFFIX)] if ref.endswith(PRESET_SUFFIX) else ref
    direct = root / f"{name}{PRESET_SUFFIX}"
    if direct.is_file():
        return direct
    matches = [p for p in root.rglob(f"*{PRESET_SUFFIX}") if p.stem == Path(name).name
               and p.relative_to(root).parts[0] not in NON_PRESET_DIRS
               and p.relative_to(root).with_suffix("").as_posix().endswith(name)]
    if len(matches) == 1:
        return matches[0]
    names = [i.name for i in list_presets()]
    if len(matches) > 1:
        found = ", ".join(sorted(m.relative_to(root).with_suffix("").as_posix() for m in matches))
        raise ConfigError(f"preset name '{ref}' is ambiguous", where=found,
                          fix="use the full preset name")
    raise ConfigError(f"no preset or file named '{ref}'",
                      fix="run 'panovln presets list' to see the presets: " + ", ".join(names[:12])
                      + (" …" if len(names) > 12 else ""))


@dataclass
class Layered:
    """Merged YAML data plus, for every dotted key, the source it came from."""

    data: dict = field(default_factory=dict)
    origin: dict[str, str] = field(default_factory=dict)
    chain: list[str] = field(default_factory=list)


def _flatten(d: dict, prefix: str = "") -> dict[str, Any]:
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict) and v:
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out


def _deep_merge(base: dict, over: dict) -> dict:
    out = copy.deepcopy(base)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = _deep_merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def _read_yaml(path: Path) -> dict:
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except yaml.YAMLError as exc:
        raise ConfigError(f"invalid YAML: {exc}", where=str(path), fix="fix the YAML syntax") from exc
    except UnicodeDecodeError as exc:
        raise ConfigError(f"the config file is not UTF-8 text ({exc.reason} at byte {exc.start})", where=str(path),
                          fix="save it as UTF-8 (e.g. iconv -f latin1 -t utf-8), or point -c at the YAML preset "
                              "you meant") from exc
    except OSError as exc:
        raise ConfigError(f"cannot read config: {exc}", where=str(path)) from exc
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError("a config file must hold a mapping at the top level", where=str(path))
    return data


def load_layers(ref: str | None, _seen: tuple[Path, ...] = ()) -> Layered:
    if ref is None:
        return Layered()
    try:
        path = resolve_preset_path(ref, relative_to=_seen[-1] if _seen else None).resolve()
    except ConfigError as exc:
        if not _seen:
            raise
        # a parent that does not resolve: the error belongs to the file holding the 'extends:'
        raise ConfigError(f"'extends: {ref}': {exc.what}", where=str(_seen[-1]),
                          fix=f"{exc.fix}; or point 'extends:' in {_seen[-1].name} at an existing preset "
                              "(paths are relative to that file)") from exc
    if path in _seen:
        raise ConfigError("circular 'extends:' chain",
                          where=" -> ".join(str(p) for p in (*_seen, path)))
    data = _read_yaml(path)
    parent = data.pop("extends", None)
    if parent is not None and not isinstance(parent, str):
        raise ConfigError("'extends:' takes exactly one parent preset (a string)", where=str(path),
                          fix="use a single parent; put shared values in that parent")
    base = load_layers(parent, (*_seen, path)) if parent else Layered()
    layered = Layered(_deep_merge(base.data, data), dict(base.origin), [*base.chain, str(path)])
    for k in _flatten(data):
        layered.origin[k] = str(path)
    return layered


def parse_override(item: str) -> tuple[str, Any]:
    if "=" not in item:
        raise ConfigError(f"--set '{item}' is not of the form dotted.key=value",
                          fix="write e.g. --set cge.budget=1.5")
    key, raw = item.split("=", 1)
    key = key.strip()
    if not key or any(not part for part in key.split(".")):
        raise ConfigError(f"--set '{item}' has an empty key", fix="write e.g. --set cge.budget=1.5")
    try:
        value = yaml.safe_load(raw) if raw.strip() else ""
    except yaml.YAMLError:
        value = raw
    return key, value


def apply_overrides(layered: Layered, overrides: list[str]) -> Layered:
    data = copy.deepcopy(layered.data)
    origin = dict(layered.origin)
    for item in overrides:
        key, value = parse_override(item)
        node = data
        parts = key.split(".")
        for p in parts[:-1]:
            if not isinstance(node.get(p), dict):
                node[p] = {}
            node = node[p]
        node[parts[-1]] = value
        origin[key] = f"--set {item}"
    return Layered(data, origin, layered.chain)


def _model_at(loc: tuple) -> type[BaseModel] | None:
    model: type[BaseModel] | None = PanovlnConfig
    for part in loc:
        if model is None or not isinstance(part, str) or part not in model.model_fields:
            return model if model is not None and part == loc[-1] else None
        ann = model.model_fields[part].annotation
        model = ann if isinstance(ann, type) and issubclass(ann, BaseModel) else None
    return model


def _source_of(dotted: str, origin: dict[str, str], chain: list[str] | tuple[str, ...] = ()) -> str:
    parts = dotted.split(".")
    for i in range(len(parts), 0, -1):
        k = ".".join(parts[:i])
        if k in origin:
            return origin[k]
    children = [v for k, v in origin.items() if k.startswith(dotted + ".")]
    if not children:
        return "defaults"
    # a whole-section error (e.g. a model validator): the last layer that set a key of it wins,
    # --set over the files, a child file (the one holding 'extends:') over its parent
    rank = {src: i for i, src in enumerate(chain)}
    return max(children, key=lambda src: (src.startswith("--set "), rank.get(src, -1)))


def format_validation_error(exc: ValidationError, origin: dict[str, str],
                            chain: list[str] | tuple[str, ...] = (), sources: list[str] | None = None) -> list[str]:
    """One line per error with its source; ``sources`` (if given) collects the sources in order."""
    lines = []
    for err in exc.errors():
        loc = tuple(err["loc"])
        dotted = ".".join(str(p) for p in loc)
        src = _source_of(dotted, origin, chain)
        if sources is not None:
            sources.append(src)
        msg = err["msg"]
        if err["type"] == "extra_forbidden":
            parent = _model_at(loc[:-1]) if len(loc) > 1 else PanovlnConfig
            allowed = sorted(parent.model_fields) if parent is not None else []
            what = "section" if len(loc) == 1 else "key"
            msg = f"unknown {what} '{loc[-1]}'; allowed: {', '.join(allowed)}"
        elif "input" in err and err["type"] not in ("missing",):
            msg = f"{msg} (got {err['input']!r})"
        lines.append(f"{dotted}: {msg}  [from {src}]")
    return lines


@dataclass(frozen=True)
class LoadedConfig:
    config: PanovlnConfig
    chain: tuple[str, ...]
    overrides: tuple[str, ...]


def load_config(ref: str | None = None, overrides: list[str] | tuple[str, ...] = ()) -> LoadedConfig:
    """Resolve ``ref`` (preset name or YAML path; None = defaults) and ``--set`` overrides.

    ``config.name``: a shipped preset's path under ``configs/`` (:func:`preset_name`); another YAML file's
    own ``name:`` (a run's ``config.resolved.yaml`` records its preset's), else its file stem; with no
    file, ``custom``; ``--set name=…`` wins over all.
    """
    layered = load_layers(ref)
    if layered.chain:
        top = layered.chain[-1]
        own = layered.origin.get("name") == top and isinstance(layered.data.get("name"), str)
        if _is_shipped(top) or not own:  # a run's config.resolved.yaml keeps the name it records
            layered.data["name"] = preset_name(top)
            layered.origin["name"] = top
    layered = apply_overrides(layered, list(overrides))
    try:
        cfg = PanovlnConfig.model_validate(layered.data)
    except ValidationError as exc:
        sources: list[str] = []
        lines = format_validation_error(exc, layered.origin, layered.chain, sources)
        files = list(dict.fromkeys(s for s in sources if not s.startswith("--set ") and s != "defaults"))
        sets = [s for s in sources if s.startswith("--set ")]
        where = ", ".join([*files, *(["the command line (" + ", ".join(dict.fromkeys(sets)) + ")"] if sets else [])])
        raise ConfigError(f"{len(lines)} invalid config value(s):\n    " + "\n    ".join(lines),
                          where=where or " -> ".join(layered.chain) or "defaults",
                          fix="correct the keys above in the file named, or drop the --set") from None
    return LoadedConfig(cfg, tuple(layered.chain), tuple(overrides))


def config_to_yaml(cfg: PanovlnConfig) -> str:
    return yaml.safe_dump(cfg.to_yaml_dict(), sort_keys=False, default_flow_style=None, width=100)
