"""What every file schema shares: the model configuration (unknown keys refused, finite
numbers, no coercion of strings or booleans into numbers), the number types with their units and
ranges, and the translation of pydantic's errors into the project's one-line messages
("KEY.PATH: reason", the form the hand-written validators used)."""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field, StringConstraints, ValidationError, model_validator

# strict: a TOML string or boolean is never read as a number (pydantic's lax mode would turn
# "1.5" into 1.5 and true into 1); an integer is a number
CONFIG = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False, frozen=True)


class FileModel(BaseModel):
    """A table of a file: its keys are the fields; any other key is refused."""

    model_config = CONFIG


def number(*, ge=None, gt=None, le=None, lt=None, description=None, default=None):
    """A finite number (int or float in TOML) within the given bounds; absent: ``default``
    (None: "not given", the loader decides)."""
    return Field(default=default, ge=ge, gt=gt, le=le, lt=lt, description=description)


def required(*, ge=None, gt=None, le=None, lt=None, description=None):
    """A number (or any field) the file must give."""
    return Field(..., ge=ge, gt=gt, le=le, lt=lt, description=description)



def exactly_one(*names, message):
    """A table's check that it gives exactly one of the keys ``names`` (``message`` if not):
    assign it in the model's body, ``_one = exactly_one("max", "min", message=...)``."""
    def check(self):
        if sum(getattr(self, name) is not None for name in names) != 1:
            raise ValueError(message)
        return self
    return model_validator(mode="after")(check)


# pattern -> what a string that does not match must be (key_pattern's reasons)
_PATTERN_REASONS = {}


def key_pattern(pattern: str, reason_text: str):
    """A string (a value, or a table's key) matching ``pattern``; one that does not is refused
    with ``reason_text``."""
    _PATTERN_REASONS[pattern] = reason_text
    return Annotated[str, StringConstraints(pattern=pattern)]


# the names pydantic gives the branches of a tagged union (Tag), and the mark of an error in a
# table's key rather than its value; not keys of the file
UNION_TAGS = {"list", "range", "name", "table", "[key]"}


def key_path(loc) -> str:
    """("events", 0, "t_s") -> "events[0].t_s"; a key with a dot in it is quoted."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
            continue
        if part in UNION_TAGS:
            continue
        text = f'"{part}"' if "." in part else part
        out += f".{text}" if out else text
    return out


def _bound(value) -> str:
    return f"{value:g}" if isinstance(value, (int, float)) else str(value)


def _got(value) -> str:
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return f"a list of {len(value)}"
    if isinstance(value, float):
        return f"{value:g}"
    return repr(value)


# pydantic's error types whose reason is one phrase and the value given
_MUST_BE = {
    "float_type": "a number", "float_parsing": "a number", "int_type": "a whole number",
    "int_parsing": "a whole number", "int_from_float": "a whole number", "finite_number": "finite",
    "string_type": "a string", "bool_type": "true or false", "model_type": "a table", "dict_type": "a table",
    "model_attributes_type": "a table", "list_type": "a list",
}
# bound checks: the context key holding the bound, and the comparison said
_BOUNDS = {"greater_than_equal": ("ge", ">="), "greater_than": ("gt", ">"), "less_than_equal": ("le", "<="),
           "less_than": ("lt", "<")}


def reason(error: dict) -> str:
    """One pydantic error as the project's reason text."""
    kind, ctx, value = error["type"], error.get("ctx") or {}, error.get("input")
    got = f"(got {_got(value)})"
    if kind == "missing":
        return "missing"
    if kind == "extra_forbidden":
        return "unknown key"
    if kind in _MUST_BE:
        return f"must be {_MUST_BE[kind]} {got}"
    if kind == "literal_error":
        return f"must be one of {ctx.get('expected', '').replace(chr(39) + ' or ', chr(39) + ', ')} {got}"
    if kind in _BOUNDS:
        key, op = _BOUNDS[kind]
        return f"must be positive {got}" if kind == "greater_than" and ctx[key] == 0 else \
            f"must be {op} {_bound(ctx[key])} {got}"
    if kind == "multiple_of" and ctx.get("multiple_of") == 1:
        return f"must be a whole number {got}"
    if kind in ("too_short", "too_long"):
        lo, hi, n = ctx.get("min_length"), ctx.get("max_length"), ctx.get("actual_length")
        if lo is not None and lo == hi:
            return f"expected {lo} items, got {n}"
        return f"expected at least {lo} items, got {n}" if kind == "too_short" else f"expected at most {hi} items, got {n}"
    if kind == "string_pattern_mismatch" and ctx.get("pattern") in _PATTERN_REASONS:
        return f"{_PATTERN_REASONS[ctx['pattern']]} {got}"
    if kind in ("values_type", "base_type"):
        return f"{error['msg']} {got}"
    if kind in ("value_error", "assertion_error"):
        msg = error["msg"]
        for prefix in ("Value error, ", "Assertion failed, "):
            if msg.startswith(prefix):
                msg = msg[len(prefix):]
        return msg
    return error["msg"]


def problems(exc: ValidationError, prefix: str = "", section_form: bool = False) -> list[str]:
    """Every error of a validation as "KEY.PATH: reason" lines, in the file's order.
    ``prefix``: prepended to every key path (a TIC's "tic"); ``section_form``: the top-level
    tables of a scenario are named "[NAME]" when the table itself is the problem."""
    out = []
    for e in exc.errors(include_url=False):
        loc = tuple(e["loc"])
        path = key_path(loc)
        if prefix:
            path = f"{prefix}.{path}" if path else prefix
        text = reason(e)
        if section_form and len(loc) == 1 and e["type"] in ("missing", "extra_forbidden"):
            text = "section missing" if e["type"] == "missing" else "unknown section"
            path = f"[{path}]"
        elif section_form and len(loc) == 1 and e["type"] in ("model_type", "dict_type", "list_type"):
            path = f"[{path}]"
        out.append(f"{path}: {text}" if path else text)
    return out


def validate(model: type[BaseModel], doc: Any, prefix: str = "", section_form: bool = False):
    """(instance, []) or (None, problem lines)."""
    try:
        return model.model_validate(doc), []
    except ValidationError as exc:
        return None, problems(exc, prefix=prefix, section_form=section_form)


def given(instance: BaseModel) -> dict:
    """The keys a table gave (not the defaults): the fields the file set, with their values."""
    return {k: getattr(instance, k) for k in instance.model_fields_set}
