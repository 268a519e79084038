"""A scenario's validation errors in one style: `key = value: expected ...`.

pydantic reports where an error lies as a location (keys, list indices and, inside tagged unions,
the tag); here the location becomes the key path of the file (`aircraft[1].mass_kg`), the value
is read from the file at that path, and the error type becomes what was expected. Validators of
the packages' sections raise `ValueError("name = value: expected ...")`, the style of every
parameter check in the project; `name` then extends the key (a cross-field check names its field).
"""
from __future__ import annotations

import re
import typing
from typing import Any

from pydantic import BaseModel, ValidationError

PARTS = re.compile(r"^(?P<key>[\w.\[\]\-]+) = (?P<value>.*?): expected (?P<expected>.*)$", re.S)
VECTOR = "a list of three finite numbers [x, y, z]"


class ScenarioError(ValueError):
    """An invalid scenario; `str()` names the key, the value and what was expected."""

    def __init__(self, key: str, value: Any, expected: str):
        super().__init__(f"{key} = {value!r}: expected {expected}")
        self.key, self.value, self.expected = key, value, expected

    @staticmethod
    def parts_of(message: str) -> tuple[str, Any, str]:
        """(key, value text, expected) of a `key = value: expected ...` message; ("", None, message) otherwise."""
        match = PARTS.match(message)
        if match is None:
            return "", None, message.removeprefix("expected ")
        return match["key"], match["value"], match["expected"]


def error_of(err: ValidationError, raw: dict, root: type[BaseModel]) -> ScenarioError:
    """The first error of `err` (validating `raw` as `root`) as a ScenarioError."""
    detail = err.errors(include_url=False)[0]
    path, annotations = _file_path(detail["loc"], root)
    kind, ctx = detail["type"], detail.get("ctx") or {}
    on_item = len(path) > 1 and isinstance(path[-1], int) and _is_vector(annotations[-2])
    if on_item or (_is_vector(annotations[-1]) and kind != "value_error"):
        path = path[:-1] if on_item else path
        expected = f"three numbers {_expected(kind, ctx)[len('a number '):]}" if kind in BOUNDS else VECTOR
        return ScenarioError(_key(path), _value_at(raw, path), expected)
    if kind in ("union_tag_invalid", "union_tag_not_found"):
        tag = ctx["discriminator"].strip("'")
        tags = ", ".join(t.strip(" '") for t in str(ctx.get("expected_tags", "")).split(","))
        return ScenarioError(_key(path + [tag]), _value_at(raw, path + [tag]),
                             f"one of {tags}" if kind == "union_tag_invalid" else "a value (the key is missing)")
    if kind == "value_error":
        return error_at(raw, path, str(ctx["error"]))
    if kind == "extra_forbidden":
        allowed = _allowed_keys(annotations[-2] if len(annotations) > 1 else root)
        return ScenarioError(_key(path), _value_at(raw, path), "no such key here" + (f" (allowed: {', '.join(allowed)})" if allowed else ""))
    return ScenarioError(_key(path), _value_at(raw, path), _expected(kind, ctx))


def error_at(raw: dict, path: list, message: str) -> ScenarioError:
    """A `name = value: expected ...` ValueError raised for the section at `path` (`name` may be
    empty, or a key path below it) as a ScenarioError, its value read from the file."""
    key, _value_text, expected = ScenarioError.parts_of(message)
    path = path + split_key(key)
    return ScenarioError(_key(path), _value_at(raw, path), expected)


BOUNDS = {"greater_than": ">", "greater_than_equal": "≥", "less_than": "<", "less_than_equal": "≤"}


def _expected(kind: str, ctx: dict) -> str:
    if kind in BOUNDS:
        limit = next(iter(ctx.values()))
        return f"a number {BOUNDS[kind]} {limit:g}"
    if kind == "literal_error":
        return "one of " + ", ".join(t.strip(" '") for t in re.split(r",| or ", ctx["expected"]) if t.strip(" '"))
    return {
        "missing": "a value (the key is missing)",
        "float_type": "a number", "int_type": "an integer", "int_from_float": "an integer",
        "finite_number": "a finite number", "string_type": "a string", "bool_type": "true or false",
        "string_too_short": "a non-empty string",
        "string_pattern_mismatch": f"a string matching {ctx.get('pattern')} (ids are uavK, K = 1, 2, ...)",
        "too_short": f"at least {ctx.get('min_length')} entries", "too_long": f"at most {ctx.get('max_length')} entries",
        "list_type": "a list", "dict_type": "a mapping", "model_type": "a mapping", "model_attributes_type": "a mapping",
    }.get(kind, kind.replace("_", " "))


# ----------------------------------------------------------------------------- locations

def _file_path(loc: tuple, root: type) -> tuple[list, list]:
    """The location without the union tags pydantic inserts, and the annotation at each of its keys
    (`[root]` for an empty location)."""
    path, annotations, annotation = [], [root], root
    for element in loc:
        annotation, tag_skipped = _descend(annotation, element)
        if tag_skipped:
            annotations[-1] = annotation
            continue
        path.append(element)
        annotations.append(annotation)
    return path, annotations


def _descend(annotation: Any, element: Any) -> tuple[Any, bool]:
    """(the annotation below `element`, whether `element` was a tagged union's tag, not a key)."""
    annotation = _unwrap(annotation)
    members = [m for m in typing.get_args(annotation) if m is not type(None)] if typing.get_origin(annotation) is typing.Union else []
    if members:
        for member in members:
            if isinstance(member, type) and issubclass(member, BaseModel) and element in _tags_of(member):
                return member, True
        annotation = members[0] if len(members) == 1 else annotation
        annotation = _unwrap(annotation)
        if len(members) == 1 and typing.get_origin(annotation) is typing.Union:
            return _descend(annotation, element)  # an optional tagged union: its tags are one level down
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        fields = annotation.model_fields
        field = fields.get(element) or next((f for f in fields.values() if f.alias == element), None)
        return (field.annotation if field is not None else None), False
    origin, args = typing.get_origin(annotation), typing.get_args(annotation)
    if origin is dict and len(args) == 2:
        return args[1], False
    if origin in (list, tuple) and args:
        return args[0], False
    return None, False


def _unwrap(annotation: Any) -> Any:
    while typing.get_origin(annotation) is typing.Annotated:
        annotation = typing.get_args(annotation)[0]
    return annotation


def _tags_of(model: type[BaseModel]) -> tuple:
    """The values of the model's discriminator (`type`, `kind` or `model`) that select it in a tagged union."""
    for name in ("type", "kind", "model"):
        field = model.model_fields.get(name)
        if field is not None and typing.get_origin(field.annotation) is typing.Literal:
            return typing.get_args(field.annotation)
    return ()


def _is_vector(annotation: Any) -> bool:
    annotation = _unwrap(annotation)
    return typing.get_origin(annotation) is tuple and len(typing.get_args(annotation)) == 3


def _allowed_keys(annotation: Any) -> list[str]:
    annotation = _unwrap(annotation)
    if typing.get_origin(annotation) is typing.Union:
        members = [m for m in typing.get_args(annotation) if m is not type(None)]
        annotation = _unwrap(members[0]) if len(members) == 1 else annotation
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return sorted(f.alias or name for name, f in annotation.model_fields.items())
    return []


def _contains(node: Any, element: Any) -> bool:
    if isinstance(node, dict):
        return element in node
    return isinstance(node, list) and isinstance(element, int) and 0 <= element < len(node)


def _value_at(raw: Any, path: list) -> Any:
    """The file's value at `path`; None where the key is missing."""
    node = raw
    for element in path:
        if not _contains(node, element):
            return None
        node = node[element]
    return node


def split_key(key: str) -> list:
    """'offsets_m.uav2' → ['offsets_m', 'uav2']; 'edges[0].to' → ['edges', 0, 'to']."""
    out: list = []
    for part in key.split("."):
        name, *indices = re.split(r"\[(\d+)\]", part)
        if name:
            out.append(name)
        out.extend(int(i) for i in indices if i)
    return out


def _key(path: list) -> str:
    text = ""
    for element in path:
        text += f"[{element}]" if isinstance(element, int) else (f".{element}" if text else str(element))
    return text
