"""The validated configuration of a run: one pydantic model, loaded from TOML, JSON or a dict.

Every section names its plugin with ``name``; the other keys of a section are the
section's common keys (below) and the chosen plugin's own ``Parameters``. Errors are
one line that names the section and key and, for unknown keys or plugin names, lists
the valid choices. docs/configuration.md documents every key with a full example.
"""

from __future__ import annotations

import copy
import json
import tomllib
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, PrivateAttr, ValidationError

from .errors import ConfigError


class _Section(BaseModel):
    """A section: common keys here, the plugin's own keys as extras."""

    model_config = ConfigDict(extra="allow", validate_assignment=True)
    name: str
    _parameters: Any = PrivateAttr(default=None)

    @property
    def parameters(self):
        """The chosen plugin's validated ``Parameters``."""
        return self._parameters


class CaseSection(_Section):
    name: str = Field(description="registered case (`sphfv cases` lists them)")
    dx: float = Field(gt=0.0, description="initial particle spacing")


class EquationSection(_Section):
    name: str = "euler"


class KernelSection(_Section):
    name: str = "cubic-spline"


class SchemeSection(_Section):
    name: str = "vila"


class ReconstructionSection(_Section):
    name: str = "first-order"


class RiemannSection(_Section):
    name: str = "rusanov"


class IntegratorSection(_Section):
    name: str = "rk3"
    cfl: float = Field(0.4, gt=0.0, description="dt = cfl min_i V_i^(1/d) / s_i")
    t_end: float = Field(ge=0.0, description="final simulated time")
    max_steps: int | None = Field(None, gt=0, description="stop after this many steps")


class DomainSection(BaseModel):
    model_config = ConfigDict(extra="forbid")
    lower: list[float] | None = None
    upper: list[float] | None = None
    periodic: bool | list[bool] = False
    boundary: str = Field("free", description="boundary plugin for the non-periodic faces")

    def periodic_axes(self, dimension: int) -> tuple[bool, ...]:
        if isinstance(self.periodic, bool):
            return (self.periodic,) * dimension
        if len(self.periodic) != dimension:
            raise ConfigError(f"[domain] periodic: {len(self.periodic)} entries for a "
                              f"{dimension}-dimensional run")
        return tuple(self.periodic)


class OutputSection(_Section):
    name: str = Field("hdf5", description="writer plugin")
    directory: str = "output"
    every: float = Field(0.0, ge=0.0, description="simulated time between snapshots; "
                                                   "0: first and last only")
    progress: bool = True


class RunConfig(BaseModel):
    """A whole run. ``case`` may be absent when the particles are given in Python."""

    model_config = ConfigDict(extra="forbid")
    case: CaseSection | None = None
    equation: EquationSection = EquationSection()
    kernel: KernelSection = KernelSection()
    scheme: SchemeSection = SchemeSection()
    reconstruction: ReconstructionSection = ReconstructionSection()
    riemann: RiemannSection = RiemannSection()
    integrator: IntegratorSection
    domain: DomainSection = DomainSection()
    output: OutputSection = OutputSection()

    def as_dict(self) -> dict:
        """The configuration with every default filled in, as it would be written."""
        return self.model_dump(mode="json", exclude_none=True)

    def to_json(self) -> str:
        return json.dumps(self.as_dict(), sort_keys=True)


PLUGIN_SECTIONS = {
    "case": "case", "equation": "equation", "kernel": "kernel", "scheme": "scheme",
    "reconstruction": "reconstruction", "riemann": "riemann", "integrator": "integrator",
    "output": "writer",
}


def _section_model(section: str):
    field = RunConfig.model_fields.get(section)
    if field is None:
        return None
    annotation = field.annotation
    for candidate in getattr(annotation, "__args__", (annotation,)):
        if isinstance(candidate, type) and issubclass(candidate, BaseModel):
            return candidate
    return None


def _common_keys(section: str) -> list[str]:
    model = _section_model(section)
    return list(model.model_fields) if model else []


def _format_error(error: dict, plugin_keys: dict[str, list[str]] | None = None) -> str:
    location = [str(part) for part in error.get("loc", ())]
    kind = error.get("type", "")
    if not location:
        return error.get("msg", "invalid configuration")
    section, rest = location[0], location[1:]
    if kind == "extra_forbidden" and not rest:
        valid = ", ".join(RunConfig.model_fields)
        return f"unknown section [{section}]; valid sections: {valid}"
    key = ".".join(rest)
    if kind == "extra_forbidden":
        valid = _common_keys(section) + (plugin_keys or {}).get(section, [])
        return f"[{section}] unknown key '{key}'; valid keys: {', '.join(dict.fromkeys(valid))}"
    if kind == "missing":
        return f"[{section}] {key}: required" if key else f"[{section}]: required"
    message = error.get("msg", "invalid")
    value = error.get("input")
    shown = "" if isinstance(value, dict) else f" (got {value!r})"
    return f"[{section}] {key}: {message}{shown}" if key else f"[{section}]: {message}{shown}"


def _raise_from(error: ValidationError, plugin_keys=None) -> None:
    messages = [_format_error(e, plugin_keys) for e in error.errors()]
    raise ConfigError("; ".join(messages)) from None


def read_source(source: str | Path | dict) -> dict:
    """The raw configuration dict from a TOML or JSON file, or a copy of a dict."""
    if isinstance(source, dict):
        return copy.deepcopy(source)
    path = Path(source)
    if not path.is_file():
        raise ConfigError(f"configuration file {str(path)!r} does not exist")
    text = path.read_text()
    try:
        if path.suffix == ".json":
            return json.loads(text)
        return tomllib.loads(text)
    except (tomllib.TOMLDecodeError, json.JSONDecodeError) as error:
        raise ConfigError(f"{path}: cannot parse: {error}") from None


def parse_override(text: str) -> tuple[str, str, Any]:
    """``section.key=value`` with a TOML value (a bare word is taken as a string)."""
    if "=" not in text or "." not in text.split("=", 1)[0]:
        raise ConfigError(f"--set {text!r}: expected section.key=value")
    path, value = text.split("=", 1)
    section, key = path.strip().split(".", 1)
    try:
        parsed = tomllib.loads(f"value = {value.strip()}")["value"]
    except tomllib.TOMLDecodeError:
        parsed = value.strip()
    return section, key, parsed


def apply_overrides(raw: dict, overrides) -> dict:
    for text in overrides:
        section, key, value = parse_override(text)
        raw.setdefault(section, {})
        if not isinstance(raw[section], dict):
            raise ConfigError(f"--set {text!r}: [{section}] is not a section")
        raw[section][key] = value
    return raw


def _merge(defaults: dict, raw: dict) -> dict:
    merged = copy.deepcopy(defaults)
    for key, value in raw.items():
        if isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = _merge(merged[key], value)
        else:
            merged[key] = value
    return merged


def load_config(source: str | Path | dict, overrides=(), registry=None) -> RunConfig:
    """Validate a run configuration; raise ConfigError with a one-line message."""
    from .registry import default_registry

    registry = registry or default_registry()
    raw = apply_overrides(read_source(source), overrides)
    if not isinstance(raw, dict):
        raise ConfigError("a configuration is a table of sections")
    case = raw.get("case")
    if isinstance(case, dict) and isinstance(case.get("name"), str):
        raw = _merge(registry.get("case", case["name"]).defaults(), raw)
    try:
        config = RunConfig.model_validate(raw)
    except ValidationError as error:
        plugin_keys = {}
        for section, kind in PLUGIN_SECTIONS.items():
            entry = raw.get(section)
            name = entry.get("name") if isinstance(entry, dict) else None
            model = _section_model(section)
            name = name or (model.model_fields["name"].default if model else None)
            if isinstance(name, str) and name in registry.names(kind):
                plugin_keys[section] = list(registry.get(kind, name).Parameters.model_fields)
        _raise_from(error, plugin_keys)
    resolve_plugins(config, registry)
    return config


def resolve_plugins(config: RunConfig, registry) -> None:
    """Validate each section's plugin-specific keys with the plugin's Parameters."""
    for section, kind in PLUGIN_SECTIONS.items():
        entry = getattr(config, section)
        if entry is None:
            continue
        try:
            plugin = registry.get(kind, entry.name)
        except ConfigError as error:
            raise ConfigError(f"[{section}] name: {error}") from None
        extras = dict(entry.model_extra or {})
        try:
            parameters = plugin.Parameters.model_validate(extras)
        except ValidationError as error:
            messages = []
            for e in error.errors():
                e = dict(e)
                e["loc"] = (section,) + tuple(e.get("loc", ()))
                messages.append(_format_error(e, {section: list(plugin.Parameters.model_fields)}))
            raise ConfigError("; ".join(messages)) from None
        entry._parameters = parameters
        entry.model_extra.clear()
        entry.model_extra.update(parameters.model_dump(mode="json"))
