"""Load a :class:`~flexarm.arm.Scenario` from TOML, with ``--set KEY=VALUE`` overrides.

The file layout (every key is documented in the README)::

    name = "..."            gravity = 9.81
    [[links]]  length, area, density, second_moment, youngs_modulus,
               shear_modulus, shear_factor, elements      (one table per link)
    [payload]  mass, inertia
    [limits]   velocity, acceleration, torque, position, jerk, torque_speed, power
               (lists, one entry per joint; a single number applies to all)
    [joints]   name, viscous, coulomb, coulomb_width, stiffness, damping, motor_inertia,
               gear_ratio   (optional: names, friction, elastic joints)
    [task]     start, goal, elbow, duration, tolerance, singularity_margin,
               settle_time, settle_tolerance, compensate
    [model]    kind, kinematics, rotary_inertia, shear, initial, damping_mass,
               damping_stiffness, damping_ratio, time_step, newton_tol, grid,
               axial_strain

Unknown keys, missing required values and invalid values raise
:class:`~flexarm.errors.ConfigError` naming the key.
"""

from __future__ import annotations

import copy
import dataclasses
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

from flexarm.arm import Arm, Joints, Limits, Link, ModelOptions, Payload, Scenario, Task
from flexarm.errors import ConfigError

__all__ = [
    "PRESETS",
    "apply_overrides",
    "dump_toml",
    "list_presets",
    "load_config",
    "load_preset",
    "parse_override",
    "scenario_from_dict",
    "scenario_to_dict",
]

PRESETS = ("paper-table3", "paper-table2", "table3-physical")

_TOP_KEYS = {"name", "gravity", "links", "payload", "limits", "task", "model", "description",
             "joints"}
_TABLES = {"payload": Payload, "limits": Limits, "task": Task, "model": ModelOptions,
           "joints": Joints}


def _field_names(cls: type) -> set[str]:
    return {f.name for f in dataclasses.fields(cls)}


def _required(cls: type) -> set[str]:
    return {
        f.name
        for f in dataclasses.fields(cls)
        if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
    }


def _build(cls: type, table: Any, prefix: str) -> Any:
    if not isinstance(table, dict):
        raise ConfigError(prefix, table, "must be a table")
    allowed = _field_names(cls)
    for key in table:
        if key not in allowed:
            raise ConfigError(f"{prefix}.{key}", table[key],
                              "unknown key; allowed keys: " + ", ".join(sorted(allowed)))
    missing = _required(cls) - set(table)
    if missing:
        key = sorted(missing)[0]
        raise ConfigError(f"{prefix}.{key}", None, "is required")
    try:
        return cls(**table)
    except ConfigError:
        raise
    except (TypeError, ValueError) as exc:  # pragma: no cover - defensive
        raise ConfigError(prefix, table, str(exc)) from None


def _build_link(table: Any, number: int) -> Link:
    """Link ``number`` (from 1); errors name its key as ``links.N.KEY``, as ``--set`` does."""
    try:
        return _build(Link, table, f"links.{number}")
    except ConfigError as exc:
        if exc.key.startswith("links.") and not exc.key.startswith(f"links.{number}"):
            raise ConfigError(f"links.{number}." + exc.key[len("links."):], exc.value,
                              exc.allowed) from None
        raise


def scenario_from_dict(data: dict[str, Any]) -> Scenario:
    """Build a validated scenario from a parsed TOML document.

    Parameters
    ----------
    data : dict
        The document, as returned by :func:`tomllib.load`.

    Returns
    -------
    Scenario
    """
    data = copy.deepcopy(data)
    for key in data:
        if key not in _TOP_KEYS:
            raise ConfigError(key, data[key],
                              "unknown key; allowed keys: " + ", ".join(sorted(_TOP_KEYS)))
    links_raw = data.get("links")
    if not isinstance(links_raw, list) or not links_raw:
        raise ConfigError("links", links_raw, "needs at least one [[links]] table")
    links = tuple(_build_link(lk, i + 1) for i, lk in enumerate(links_raw))
    m = len(links)
    limits_raw = dict(data.get("limits") or {})
    for key in ("velocity", "acceleration", "torque", "jerk", "power"):
        if key in limits_raw and isinstance(limits_raw[key], (int, float)) \
                and not isinstance(limits_raw[key], bool):
            limits_raw[key] = [limits_raw[key]] * m
    for key in ("velocity", "acceleration", "torque", "position", "jerk", "power"):
        value = limits_raw.get(key)
        if isinstance(value, list) and len(value) != m:
            raise ConfigError(f"limits.{key}", value,
                              f"must have {m} entries, one per link ({m} [[links]] tables)")
    if "limits" not in data:
        raise ConfigError("limits", None, "is required: velocity, acceleration, torque")
    limits = _build(Limits, limits_raw, "limits")
    joints_raw = dict(data.get("joints") or {}) if isinstance(data.get("joints", {}), dict) \
        else data["joints"]
    if isinstance(joints_raw, dict):
        for key in ("viscous", "coulomb", "stiffness", "damping", "motor_inertia",
                    "gear_ratio"):
            v = joints_raw.get(key)
            if isinstance(v, (int, float)) and not isinstance(v, bool):
                joints_raw[key] = [v] * m
    joints = _build(Joints, joints_raw, "joints")
    payload = _build(Payload, data.get("payload", {}), "payload")
    if "task" not in data:
        raise ConfigError("task", None, "is required: start, goal, ...")
    task = _build(Task, data["task"], "task")
    model = _build(ModelOptions, data.get("model", {}), "model")
    name = data.get("name", "arm")
    if not isinstance(name, str):
        raise ConfigError("name", name, "must be a string")
    gravity = data.get("gravity", 9.81)
    arm = Arm(links=links, limits=limits, payload=payload, gravity=gravity, name=name,
              joints=joints)
    return Scenario(arm=arm, task=task, model=model)


def scenario_to_dict(scenario: Scenario) -> dict[str, Any]:
    """Inverse of :func:`scenario_from_dict` (round-trips exactly)."""

    def table(obj: Any) -> dict[str, Any]:
        out = {}
        for f in dataclasses.fields(obj):
            value = getattr(obj, f.name)
            if value is None:
                continue
            if isinstance(value, tuple):
                value = _lists(value)
            out[f.name] = value
        return out

    arm = scenario.arm
    out = {
        "name": arm.name,
        "gravity": arm.gravity,
        "links": [table(lk) for lk in arm.links],
        "payload": table(arm.payload),
        "limits": table(arm.limits),
        "task": table(scenario.task),
        "model": table(scenario.model),
    }
    if not arm.joints.is_default:      # the table only when set (older files unchanged)
        out["joints"] = table(arm.joints)
    return out


def _lists(value: Any) -> Any:
    """Nested tuples as nested lists (TOML arrays)."""
    return [_lists(v) for v in value] if isinstance(value, (tuple, list)) else value


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value) if isinstance(value, int) else repr(float(value))
    if isinstance(value, str):
        return _toml_string(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {value!r} as TOML")


_TOML_ESCAPES = {"\\": "\\\\", '"': '\\"', "\b": "\\b", "\t": "\\t", "\n": "\\n",
                 "\f": "\\f", "\r": "\\r"}


def _toml_string(text: str) -> str:
    """A TOML basic string: backslash, quote and every control character escaped."""
    out = []
    for ch in text:
        if ch in _TOML_ESCAPES:
            out.append(_TOML_ESCAPES[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04X}")
        elif 0xD800 <= ord(ch) <= 0xDFFF:  # a lone surrogate cannot be written as UTF-8
            out.append("\\uFFFD")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def dump_toml(scenario: Scenario) -> str:
    """The scenario as a TOML document that :func:`load_config` reads back."""
    data = scenario_to_dict(scenario)
    lines = [f"name = {_toml_value(data['name'])}", f"gravity = {_toml_value(data['gravity'])}"]
    for link in data["links"]:
        lines += ["", "[[links]]"] + [f"{k} = {_toml_value(v)}" for k, v in link.items()]
    for key in ("payload", "limits", "task", "model", "joints"):
        if key not in data:
            continue
        lines += ["", f"[{key}]"] + [f"{k} = {_toml_value(v)}" for k, v in data[key].items()]
    return "\n".join(lines) + "\n"


def parse_override(text: str) -> tuple[str, Any]:
    """Split ``KEY=VALUE``; VALUE is read as a TOML value, else as a plain string."""
    if "=" not in text:
        raise ConfigError("--set", text, "must look like KEY=VALUE, e.g. task.elbow=-1")
    key, raw = text.split("=", 1)
    key = key.strip()
    if not key:
        raise ConfigError("--set", text, "must look like KEY=VALUE, e.g. task.elbow=-1")
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    return key, value


def apply_overrides(data: dict[str, Any], overrides: list[tuple[str, Any]]) -> dict[str, Any]:
    """Apply dotted-key overrides to a parsed document.

    ``links.KEY`` sets KEY on every link; ``links.N.KEY`` (N from 1) on link N only.
    """
    data = copy.deepcopy(data)
    for key, value in overrides:
        parts = key.split(".")
        if parts[0] == "links":
            links = data.get("links") or []
            if len(parts) == 2:
                for link in links:
                    link[parts[1]] = value
                continue
            if len(parts) == 3 and parts[1].isdigit():
                idx = int(parts[1])
                if not 1 <= idx <= len(links):
                    raise ConfigError(key, value, f"link number must be in 1..{len(links)}")
                links[idx - 1][parts[2]] = value
                continue
            raise ConfigError(key, value, "use links.KEY (all links) or links.N.KEY (link N)")
        if len(parts) == 1:
            if parts[0] not in ("name", "gravity"):
                raise ConfigError(key, value, "only name and gravity are top-level keys; "
                                  "use TABLE.KEY, e.g. task.elbow")
            data[parts[0]] = value
        elif len(parts) == 2:
            if parts[0] not in _TABLES:
                raise ConfigError(key, value, "unknown table; allowed: links, "
                                  + ", ".join(sorted(_TABLES)))
            table = data.setdefault(parts[0], {})
            table[parts[1]] = value
        else:
            raise ConfigError(key, value, "too many dots; use TABLE.KEY")
    return data


def _read_toml_text(text: str, origin: str) -> dict[str, Any]:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(origin, "<file>", f"is not valid TOML: {exc}") from None


def list_presets() -> dict[str, str]:
    """Bundled presets and their one-line descriptions."""
    out = {}
    for name in PRESETS:
        data = _preset_dict(name)
        out[name] = str(data.get("description", data.get("name", name)))
    return out


def _preset_dict(name: str) -> dict[str, Any]:
    if name not in PRESETS:
        raise ConfigError("--preset", name, "unknown preset; available: " + ", ".join(PRESETS))
    text = resources.files("flexarm.presets").joinpath(f"{name}.toml").read_text("utf-8")
    return _read_toml_text(text, f"preset {name}")


def load_preset(name: str, overrides: list[tuple[str, Any]] | None = None) -> Scenario:
    """A bundled preset, optionally overridden."""
    data = _preset_dict(name)
    data.pop("description", None)
    return scenario_from_dict(apply_overrides(data, overrides or []))


def load_config(path: str | Path, overrides: list[tuple[str, Any]] | None = None) -> Scenario:
    """A TOML file, optionally overridden."""
    path = Path(path)
    try:
        text = path.read_text("utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError("--config", str(path), f"cannot be read: {exc.__class__.__name__}: "
                          f"{getattr(exc, 'strerror', None) or exc}") from None
    data = _read_toml_text(text, f"--config {path}")
    data.pop("description", None)
    return scenario_from_dict(apply_overrides(data, overrides or []))
