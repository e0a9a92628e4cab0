"""One way to read every config file: YAML into a typed dataclass whose keys are locked.

A typo is an error naming the key and the known ones (robomimic's locked configs); a value of the
wrong type is an error naming the key and the type. `configs_dir()` is where the project's
configs live (policies, DroQ, splits, benchmark budgets).
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path
from typing import Any, TypeVar

import yaml

from rp1m_bench.errors import Rp1mError

T = TypeVar("T")


def configs_dir() -> Path:
    """Returns the folder of the project's configs ($RP1M_CONFIGS, else the repo's configs/)."""
    return Path(os.environ.get("RP1M_CONFIGS", Path(__file__).resolve().parents[1] / "configs"))


def parse_overrides(texts: list[str] | None) -> dict:
    """The config overrides of `--set key=value ...` (values read as YAML: 1e-3, true, [1, 2])."""
    out = {}
    for text in texts or []:
        key, sep, value = text.partition("=")
        if not sep or not key:
            raise Rp1mError(f"--set takes key=value, got {text!r}")
        out[key] = yaml.safe_load(value)
    return out


def read_yaml(path: Path) -> Any:
    """Returns a YAML file's contents (None for an empty file); Rp1mError names the file otherwise."""
    path = Path(path)
    try:
        return yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise Rp1mError(f"{path}: cannot read the config file: {exc}") from None


def _coerce(value: Any, kind: str) -> Any:
    """Returns value as the annotated type `kind` (a string: the modules use postponed annotations)."""
    kind = kind.replace(" ", "")
    if kind.endswith("|None"):
        return None if value is None else _coerce(value, kind[: -len("|None")])
    if kind in ("int", "float") and isinstance(value, bool):
        raise ValueError
    if kind == "int":
        if isinstance(value, float) and not value.is_integer():
            raise ValueError
        return int(value)
    if kind == "float":
        return float(value)
    if kind.startswith(("tuple", "list")):
        if isinstance(value, (str, bytes, dict)):
            raise ValueError
        return list(value)
    if kind == "str":
        return str(value)
    if kind == "bool" and not isinstance(value, bool):
        raise ValueError
    if kind.startswith("dict") and not isinstance(value, dict):
        raise ValueError
    return value


def locked(cls: type[T], data: Any, what: str, coerce: bool = True) -> T:
    """Returns cls(**data) for a dataclass `cls`: unknown keys are a ValueError naming them and
    the known ones ("unknown {what} keys [...]"), and with `coerce` each value is converted to its
    field's type or a ValueError names it ("{what} {key}: value is not a type")."""
    if not isinstance(data, dict):
        raise ValueError(f"{what}: expected a mapping of keys to values, got {type(data).__name__}")
    known = {f.name: f for f in dataclasses.fields(cls) if f.init}
    unknown = sorted(set(data) - set(known))
    if unknown:
        raise ValueError(f"unknown {what} keys {unknown}; known: {sorted(known)}")
    required = {k for k, f in known.items()
                if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING}
    missing = sorted(required - set(data))
    if missing:
        raise ValueError(f"missing {what} keys {missing}")
    if not coerce:
        return cls(**data)
    values = {}
    for key, value in data.items():
        kind = known[key].type if isinstance(known[key].type, str) else known[key].type.__name__
        try:
            values[key] = _coerce(value, kind)
        except (TypeError, ValueError):
            raise ValueError(f"{what} {key}: {value!r} is not a {kind}") from None
    return cls(**values)


def load_locked(cls: type[T], path: Path, what: str, overrides: dict | None = None) -> T:
    """Returns the dataclass `cls` from the YAML file at `path`, with `overrides` applied."""
    data = read_yaml(path) or {}
    if not isinstance(data, dict):
        raise Rp1mError(f"{path}: expected a mapping of keys to values, got {type(data).__name__}")
    return locked(cls, {**data, **(overrides or {})}, what)
