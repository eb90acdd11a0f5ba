"""Typed settings: one frozen dataclass per settings file, checked when a spec is made.

Used by every layer (the algorithms' settings files, the task registry, the presets, the experts'
settings), so it sits at the bottom, beside the errors. The YAML files stay the source (their
resolved dicts are what a run id hashes and `config.json` records, so committed run ids do not
move); each file's dataclass says which keys it must have and of which type. `check_settings`
turns a resolved dict into that dataclass or fails with one line naming the file, the key and the
valid choices: an unknown, missing or ill-typed key, a value outside a `Literal`'s choices, or a
number outside its `Range` (`PositiveInt`, `Probability`, ...: a batch of 0 rows, a discount of
1.5), fails before any run starts instead of as N failed runs.
"""
from __future__ import annotations

import dataclasses
import math
import types
import typing
from dataclasses import dataclass
from typing import Annotated, Any, Literal, TypeVar, get_args, get_origin

T = TypeVar("T")
UNIONS = (typing.Union, types.UnionType)  # Optional[X] and X | Y


@dataclass(frozen=True)
class Range:
    """The values a numeric setting may take, attached as `Annotated[int, Range(low=1)]`."""

    low: float | None = None
    high: float | None = None
    low_open: bool = False  # low itself excluded
    high_open: bool = False

    def __contains__(self, value: float) -> bool:
        above = self.low is None or (value > self.low if self.low_open else value >= self.low)
        below = self.high is None or (value < self.high if self.high_open else value <= self.high)
        return above and below

    def __str__(self) -> str:
        if self.low is not None and self.high is not None:
            return f"in {'(' if self.low_open else '['}{self.low:g}, {self.high:g}{')' if self.high_open else ']'}"
        if self.low is not None:
            return f"{'>' if self.low_open else '>='} {self.low:g}"
        return f"{'<' if self.high_open else '<='} {self.high:g}"


# The ranges the settings files use (a count of layers' units, of steps, of rows; a rate; a share)
PositiveInt = Annotated[int, Range(low=1)]
Count = Annotated[int, Range(low=0)]
PositiveFloat = Annotated[float, Range(low=0, low_open=True)]
NonNegativeFloat = Annotated[float, Range(low=0)]
Probability = Annotated[float, Range(0, 1)]
Discount = Annotated[float, Range(0, 1, low_open=True)]  # gamma: 1 keeps every future reward, 0 none
Widths = tuple[PositiveInt, ...]  # hidden layer sizes


def check_settings(schema: type[T], values: dict[str, Any], where: str) -> T:
    """`values` as a `schema` instance, every key and type checked (nested sections are dataclasses)."""
    if not isinstance(values, dict):
        raise ValueError(f"{where}: expected a section of settings, got {values!r}")
    fields = {f.name: f for f in dataclasses.fields(schema)}
    unknown = sorted(set(values) - set(fields))
    if unknown:
        raise ValueError(f"{where}: unknown setting {', '.join(unknown)}; valid: {', '.join(sorted(fields))}")
    hints = typing.get_type_hints(schema, include_extras=True)  # with each field's Range
    checked = {}
    for name, field in fields.items():
        if name not in values:
            if field.default is dataclasses.MISSING and field.default_factory is dataclasses.MISSING:
                raise ValueError(f"{where}: missing setting {name!r}")
            continue
        checked[name] = _checked(hints[name], values[name], f"{where}: {name}")
    return schema(**checked)


def with_defaults(schema: type, values: dict[str, Any]) -> dict[str, Any]:
    """`values` with each setting the schema gives a default and `values` leaves out, at that
    default (nested sections too): the settings `bench run --set` may change. The resolved config
    (and so a run id) gains such a key only when it is set."""
    hints, out = typing.get_type_hints(schema), dict(values)
    for field in dataclasses.fields(schema):
        if field.name in out:
            if dataclasses.is_dataclass(hints[field.name]) and isinstance(out[field.name], dict):
                out[field.name] = with_defaults(hints[field.name], out[field.name])
        elif field.default is not dataclasses.MISSING:
            out[field.name] = field.default
    return out


def _checked(hint: Any, value: Any, where: str) -> Any:
    origin, args = get_origin(hint), get_args(hint)
    if dataclasses.is_dataclass(hint):
        return check_settings(hint, value, where)
    if origin is Annotated:
        base, *ranges = args
        value = _checked(base, value, where)
        if any(isinstance(r, Range) and value not in r for r in ranges):
            raise ValueError(f"{where} is {value!r}; expected {_describe(hint)}")
        return value
    if origin is Literal:
        if value not in args:
            raise ValueError(f"{where} is {value!r}; valid: {', '.join(map(str, args))}")
        return value
    if origin in UNIONS:
        for option in args:
            try:
                return _checked(option, value, where)
            except ValueError:
                pass
        raise ValueError(f"{where} is {value!r}; expected {_describe(hint)}")
    if hint is type(None):
        if value is not None:
            raise ValueError(f"{where} is {value!r}; expected nothing (null)")
        return None
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise ValueError(f"{where} is {value!r}; expected a list ({_describe(hint)})")
        items = args[:1] * len(value) if len(args) == 2 and args[1] is Ellipsis else args
        if len(items) != len(value):
            raise ValueError(f"{where} is {value!r}; expected {len(items)} values")
        return tuple(_checked(h, v, f"{where}[{i}]") for i, (h, v) in enumerate(zip(items, value)))
    if hint is bool:
        if not isinstance(value, bool):
            raise ValueError(f"{where} is {value!r}; expected true or false")
        return value
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(f"{where} is {value!r}; expected an integer")
        return value
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ValueError(f"{where} is {value!r}; expected a finite number")
        return float(value)
    if hint is str:
        if not isinstance(value, str):
            raise ValueError(f"{where} is {value!r}; expected a word")
        return value
    if hint is dict:  # a free-form record (a task's standing pose): its reader checks its keys
        if not isinstance(value, dict):
            raise ValueError(f"{where} is {value!r}; expected a section")
        return value
    raise TypeError(f"{where}: settings type {hint!r} is not supported")  # a schema bug, not user input


def _describe(hint: Any) -> str:
    origin, args = get_origin(hint), get_args(hint)
    if origin is Annotated:
        return " ".join([_describe(args[0]), *(str(r) for r in args[1:] if isinstance(r, Range))])
    if origin is Literal:
        return " or ".join(map(repr, args))
    if origin in UNIONS:
        return " or ".join(_describe(a) for a in args)
    if origin is tuple:
        return "a list of " + _describe(args[0])
    return {int: "an integer", float: "a number", bool: "true or false", str: "a word", dict: "a section",
            type(None): "null"}.get(hint, getattr(hint, "__name__", str(hint)))
