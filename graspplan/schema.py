"""Reading YAML files into validated, frozen pydantic models.

Every file graspplan reads (contacts files, scenes, experiment configs) goes through
:func:`load_yaml_model`, so a missing file, broken YAML, an unknown key or a wrong type always comes
back as one :class:`~graspplan.errors.ConfigError` naming the file, the key path and what was
expected.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, TypeVar

import yaml
from pydantic import BaseModel, ConfigDict, ValidationError

from graspplan.errors import ConfigError

ModelT = TypeVar("ModelT", bound=BaseModel)


class StrictModel(BaseModel):
    """Base for file schemas: unknown keys are rejected, values are not coerced, instances frozen."""

    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)


def read_yaml(path: str | os.PathLike) -> Any:
    """Parse a YAML file, raising :class:`ConfigError` for a missing file or broken YAML."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError("file not found" if not path.exists() else "not a file", source=path)
    try:
        with path.open(encoding="utf-8") as stream:
            return yaml.safe_load(stream)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        raise ConfigError(f"invalid YAML{where}: {exc.problem}", source=path) from None
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        raise ConfigError(f"invalid YAML: {exc}", source=path) from None


def key_path(loc: tuple[int | str, ...]) -> str:
    """Format a pydantic error location as ``a.b[2].c``."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += f".{part}" if out else str(part)
    return out or "<top level>"


def _describe(error: dict[str, Any]) -> str:
    kind = error["type"]
    if kind == "extra_forbidden":
        return "unknown key"
    if kind == "missing":
        return "required key is missing"
    message = error["msg"]
    if "input" in error and kind not in ("model_type", "dict_type"):
        shown = repr(error["input"])
        if len(shown) > 60:
            shown = shown[:57] + "..."
        message += f" (got {shown})"
    return message


def validation_error(exc: ValidationError, source: str | os.PathLike | None) -> ConfigError:
    """Turn the first error of a pydantic ValidationError into a ConfigError."""
    errors = exc.errors()
    first = errors[0]
    more = f" (and {len(errors) - 1} more problems)" if len(errors) > 1 else ""
    return ConfigError(_describe(first) + more, source=source, field=key_path(first["loc"]))


def parse_model(model: type[ModelT], data: Any, source: str | os.PathLike | None = None) -> ModelT:
    """Validate already-parsed data against ``model``, naming ``source`` in any error."""
    if data is None:
        raise ConfigError("file is empty", source=source)
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise validation_error(exc, source) from None


def load_yaml_model(model: type[ModelT], path: str | os.PathLike) -> ModelT:
    """Read ``path`` and validate it against ``model``."""
    return parse_model(model, read_yaml(path), source=path)
