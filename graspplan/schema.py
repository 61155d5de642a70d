"""Reading YAML files into validated, frozen pydantic models.

Every file graspplan reads (contacts files, scenes, robot specs, experiment and grasps configs)
goes through :func:`load_yaml_model` (or :func:`read_yaml` and :func:`parse_model`), so a missing
or unreadable file, broken YAML, an unknown key, a wrong type or a value out of its range always
comes back as one :class:`~graspplan.errors.ConfigError` naming the file, the key path and what was
expected.

Conventions every schema follows:

- :class:`StrictModel`: unknown keys are refused, values are not coerced (``"0.1"`` is not a
  number), every float must be finite (``.inf`` and ``.nan`` are refused), instances are frozen.
- Every numeric field has a documented range (``Field(ge=..., le=...)``); sizes that drive memory
  or time (counts, rates, grid steps) get an upper bound whose reason is written beside it.
- YAML numbers in exponent form without a dot (``1e2``, ``5E-3``) are numbers, as in YAML 1.2;
  PyYAML's YAML 1.1 resolver would read them as strings.
- A path a user gives is checked with :func:`check_input_file` before it is opened, so an
  unreadable name (too long, a directory, no permission) is a one-line error too; a path named
  inside a file (a config's scene, a scene's mesh, a robot) with :func:`check_named_file`, whose
  error blames that file and key.
- Command-line flags that override a file's value are checked against the same field with
  :func:`check_value`, naming the flag.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Annotated, Any, TypeVar

import yaml
from pydantic import BaseModel, ConfigDict, TypeAdapter, ValidationError

from graspplan.errors import ConfigError, InputError

ModelT = TypeVar("ModelT", bound=BaseModel)


class StrictModel(BaseModel):
    """Base for file schemas: unknown keys are rejected, values are not coerced, floats must be
    finite, instances are frozen."""

    model_config = ConfigDict(extra="forbid", strict=True, frozen=True, allow_inf_nan=False)


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader, plus YAML 1.2's exponent floats without a dot (``1e2``, ``-5E-3``)."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


def describe_os_error(exc: OSError) -> str:
    """The reason of an OSError in words, e.g. ``File name too long``."""
    return exc.strerror or str(exc) or type(exc).__name__


def _file_problem(path: Path) -> tuple[str, str] | None:
    """Why ``path`` is not a readable regular file: ("missing" | "not_file" | "unreadable", the
    OS's reason), or None."""
    try:
        if not path.exists():
            return "missing", ""
        if not path.is_file():
            return "not_file", ""
        with path.open("rb"):
            pass
    except OSError as exc:
        return "unreadable", describe_os_error(exc)
    return None


def check_input_file(path: str | os.PathLike, *, field: str | None = None, what: str = "file",
                     error: type[InputError] = InputError) -> Path:
    """``path`` as a Path if it names a readable regular file; ``error`` naming it otherwise.

    Args:
        path: the file (as given by the user or by another file).
        field: the key path (or flag) that named it, if any.
        what: what the file is, for the message ("file", "mesh file", ...).
        error: the InputError subclass to raise.
    """
    text = os.fspath(path)
    if text == "":
        raise error(f"expected a {what} name, got ''", field=field)
    path = Path(text)
    problem = _file_problem(path)
    if problem is not None:
        kind, reason = problem
        message = {"missing": f"{what} not found", "not_file": f"not a {what} (a directory or a device)",
                   "unreadable": f"cannot read the {what}: {reason}"}[kind]
        raise error(message, source=path, field=field)
    return path


def check_named_file(path: str | os.PathLike, *, source: str | os.PathLike | None, field: str, what: str,
                     error: type[InputError] = ConfigError) -> Path:
    """``path``, a file named by key ``field`` of file ``source`` (a config's scene, a scene's
    mesh), as a Path if it is a readable regular file; otherwise ``error`` blaming ``source`` and
    ``field`` and naming the file, e.g. ``bench.yaml: scene: scene file /x/y.yaml not found``."""
    text = os.fspath(path)
    if text == "":
        raise error(f"expected a {what} name, got ''", source=source, field=field)
    problem = _file_problem(Path(text))
    if problem is not None:
        kind, reason = problem
        message = {"missing": f"{what} {text} not found",
                   "not_file": f"{what} {text} is not a file (a directory or a device)",
                   "unreadable": f"cannot read the {what} {text}: {reason}"}[kind]
        raise error(message, source=source, field=field)
    return Path(text)


def read_yaml(path: str | os.PathLike) -> Any:
    """Parse a YAML file, raising :class:`ConfigError` for a missing, unreadable or broken file."""
    path = check_input_file(path, error=ConfigError)
    try:
        with path.open(encoding="utf-8") as stream:
            return yaml.load(stream, Loader=_Loader)  # noqa: S506 (a SafeLoader subclass)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        raise ConfigError(f"invalid YAML{where}: {exc.problem}", source=path) from None
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        raise ConfigError(f"invalid YAML: {exc}", source=path) from None
    except OSError as exc:
        raise ConfigError(f"cannot read the file: {describe_os_error(exc)}", source=path) from None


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
    message = error["msg"].removeprefix("Value error, ")  # a check's own words say what was expected
    if "input" in error and kind not in ("model_type", "dict_type"):
        shown = repr(error["input"])
        if len(shown) > 60:
            shown = shown[:57] + "..."
        message += f" (got {shown})"
    return message


def _user_path(loc: tuple, data: Any, missing: bool = False) -> tuple[tuple, int | None]:
    """The part of a pydantic error location that is a key path of ``data``, and the length of
    that path where pydantic first added a label of its own (a union branch such as ``float`` or
    ``list[float]``, or a tagged-union tag such as ``box``), None if it added none. For a missing
    key (``missing``) the last part is that key."""
    path: list = []
    branch = None
    current = data
    for i, part in enumerate(loc):
        if missing and i == len(loc) - 1:
            pass
        elif isinstance(current, dict) and part in current:
            current = current[part]
        elif isinstance(current, list) and isinstance(part, int) and 0 <= part < len(current):
            current = current[part]
        else:  # not a key of the user's data: a label pydantic added
            branch = len(path) if branch is None else branch
            continue
        path.append(part)
    return tuple(path), branch


def _primary(exc: ValidationError, data: Any) -> tuple[dict[str, Any], tuple, int]:
    """The error to report, its user key path, and how many separate problems ``exc`` holds.

    The first problem is reported. When it is in a field that accepts several forms (``1.0`` or
    ``[1, 2, 3]``), pydantic reports one error per form; the one that got furthest into the value
    is the one the user meant, and the others are not separate problems."""
    located = [(error, *_user_path(tuple(error["loc"]), data, error["type"] == "missing")) for error in exc.errors()]
    groups = [path if branch is None else path[:branch] for _, path, branch in located]
    candidates = [(error, path) for (error, path, _), group in zip(located, groups) if group == groups[0]]
    error, path = max(candidates, key=lambda item: len(item[1]))  # max keeps the first of equals
    return error, path, len(dict.fromkeys(groups))


def validation_error(exc: ValidationError, source: str | os.PathLike | None, data: Any = None,
                     prefix: str = "") -> ConfigError:
    """Turn a pydantic ValidationError of ``data`` into one ConfigError naming ``source`` and the
    user's key path (under ``prefix``, e.g. ``--time-limit`` for a flag)."""
    error, path, problems = _primary(exc, data)
    more = f" (and {problems - 1} more problems)" if problems > 1 else ""
    field = ".".join(part for part in (prefix, key_path(path) if path else "") if part) or "<top level>"
    return ConfigError(_describe(error) + more, source=source, field=field)


def first_error_location(exc: ValidationError, data: Any) -> tuple:
    """The user's key path (a tuple) of the problem :func:`validation_error` reports."""
    return _primary(exc, data)[1]


def parse_model(model: type[ModelT], data: Any, source: str | os.PathLike | None = None) -> ModelT:
    """Validate already-parsed data against ``model``, naming ``source`` in any error."""
    if data is None:
        raise ConfigError("file is empty", source=source)
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise validation_error(exc, source, data) from None


def load_yaml_model(model: type[ModelT], path: str | os.PathLike) -> ModelT:
    """Read ``path`` and validate it against ``model``."""
    return parse_model(model, read_yaml(path), source=path)


_STRICT_VALUE = ConfigDict(strict=True, allow_inf_nan=False)


def check_value(model: type[BaseModel], name: str, value: Any, flag: str) -> Any:
    """``value`` validated against field ``name`` of ``model`` (its type and range), for a
    command-line flag that overrides it; ConfigError naming ``flag`` otherwise."""
    info = model.model_fields[name]
    annotation = Annotated[info.annotation, *info.metadata] if info.metadata else info.annotation
    adapter = TypeAdapter(annotation, config=_STRICT_VALUE)
    try:
        return adapter.validate_python(value)
    except ValidationError as exc:
        raise validation_error(exc, None, value, prefix=flag) from None
