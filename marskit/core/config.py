"""Frozen-dataclass configs: read from TOML, overridden by command-line options, written to JSON.

Every stage has one config dataclass; the same object is stored in the run folder and the artifact.
A field's help text lives once, in its metadata (`setting`), and the command line reads it from there.
Every stage merges its settings by one rule (`resolve_config`): defaults < TOML file < command line,
and a resumed run keeps its recorded values, refusing any file or option that would change them.
"""

from __future__ import annotations

import dataclasses
import tomllib
import types
import typing
from pathlib import Path
from typing import Any, TypeVar

from marskit.errors import ConfigError

T = TypeVar("T")
HELP = "help"


def setting(default: Any = dataclasses.MISSING, help: str = "", **kwargs: Any) -> Any:
    """A config field with its help text (shown by `--help` and the docs), e.g.
    `steps: int = setting(300_000, "environment steps to train for")`."""
    return dataclasses.field(default=default, metadata={HELP: help}, **kwargs)


def field_help(cls: type, name: str) -> str:
    """The help text of field `name` of config class `cls`, with its default."""
    for f in dataclasses.fields(cls):  # type: ignore[arg-type]
        if f.name == name:
            text = f.metadata.get(HELP, "")
            symbol = text.split(" ", 1)[0].endswith(":")  # a paper symbol such as "c:" keeps its case
            return (text if symbol else text[:1].upper() + text[1:]) + ("" if text.endswith(".") else ".")
    raise KeyError(f"{cls.__name__} has no field {name!r}")


def config_to_dict(config: Any) -> dict[str, Any]:
    """The JSON-ready form of a config dataclass (nested dataclasses become tables)."""
    return dataclasses.asdict(config)


def config_from_dict(cls: type[T], values: dict[str, Any], source: str = "config") -> T:
    """Build `cls` from a mapping, refusing unknown keys and values of the wrong type."""
    fields = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    unknown = sorted(set(values) - set(fields))
    if unknown:
        raise ConfigError(
            f"{source}: unknown key(s) {', '.join(unknown)}; valid keys: {', '.join(sorted(fields))}"
        )
    hints = typing.get_type_hints(cls)
    kwargs = {name: _coerce(hints[name], value, f"{source}: {name}") for name, value in values.items()}
    try:
        return cls(**kwargs)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{source}: {exc}") from None


def load_config(cls: type[T], file: Path | None = None, overrides: dict[str, Any] | None = None) -> T:
    """Config from an optional TOML file, then the non-None `overrides` on top (the command line wins)."""
    values: dict[str, Any] = {}
    if file is not None:
        values = read_toml(file)
    for key, value in (overrides or {}).items():
        if value is not None:
            values[key] = value
    return config_from_dict(cls, values, source=str(file) if file else "config")


def resolve_config(
    cls: type[T],
    file: Path | None = None,
    overrides: dict[str, Any] | None = None,
    recorded: dict[str, Any] | None = None,
    source: str = "run",
) -> T:
    """The stage's config by the one merge rule: defaults < TOML `file` < non-None `overrides`.

    With `recorded` (the values a run was started with, to resume it) those values are kept, and any
    file or option that gives another value is refused: a resumed run ends as it would have.
    """
    if recorded is None:
        return load_config(cls, file, overrides)
    given = read_toml(file) if file is not None else {}
    given.update({k: v for k, v in (overrides or {}).items() if v is not None})
    changed = sorted(key for key, value in given.items() if _differs(value, recorded.get(key)))
    if changed:
        shown = ", ".join(f"{k}={recorded.get(k)!r}" for k in changed)
        raise ConfigError(f"{source} was started with {shown}; resume it without options that change them")
    return config_from_dict(cls, recorded, source=source)


def _differs(given: Any, recorded: Any) -> bool:
    """Whether a given value changes a recorded one (a table only by the keys it gives)."""
    given, recorded = _comparable(given), _comparable(recorded)
    if isinstance(given, dict) and isinstance(recorded, dict):
        return any(_differs(v, recorded.get(k)) for k, v in given.items())
    return given != recorded


def _comparable(value: Any) -> Any:
    """Values as they look in JSON (tuples as lists, dataclasses as tables), for comparisons."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        value = dataclasses.asdict(value)
    if isinstance(value, dict):
        return {k: _comparable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_comparable(v) for v in value]
    if isinstance(value, int | float) and not isinstance(value, bool):
        return float(value)
    return value


def read_toml(file: Path) -> dict[str, Any]:
    try:
        with open(file, "rb") as handle:
            return tomllib.load(handle)
    except FileNotFoundError:
        raise ConfigError(f"config file {file} does not exist") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"config file {file} is not valid TOML: {exc}") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(
            f"config file {file} is not UTF-8 text (byte {exc.start}); TOML files must be UTF-8: re-save it"
        ) from None
    except IsADirectoryError:
        raise ConfigError(f"config file {file} is a folder, not a TOML file") from None


def _coerce(hint: Any, value: Any, where: str) -> Any:
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        options = [a for a in typing.get_args(hint) if a is not type(None)]
        if value is None:
            return None
        for option in options:
            try:
                return _coerce(option, value, where)
            except ConfigError:
                continue
        raise ConfigError(f"{where}: {value!r} is not a valid value")
    if dataclasses.is_dataclass(hint):
        if isinstance(hint, type) and isinstance(value, hint):
            return value
        if not isinstance(value, dict):
            raise ConfigError(f"{where}: expected a table, got {value!r}")
        return config_from_dict(hint, value, source=where)
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise ConfigError(f"{where}: expected a list, got {value!r}")
        item = typing.get_args(hint)[0] if typing.get_args(hint) else Any
        return tuple(_coerce(item, v, where) for v in value)
    if origin is typing.Literal:
        if value not in typing.get_args(hint):
            choices = ", ".join(map(str, typing.get_args(hint)))
            raise ConfigError(f"{where}: {value!r} is not one of {choices}")
        return value
    if hint is float and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if hint in (int, float, str, bool) and not (
        isinstance(value, hint) and not (hint is int and isinstance(value, bool))
    ):
        raise ConfigError(f"{where}: expected {hint.__name__}, got {value!r}")
    return value
