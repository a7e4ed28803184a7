"""A minimal TOML writer for the tests that write bad input files (tables of scalars and lists)."""

import json


def _toml_value(x):
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, (int, float)):
        return repr(x)
    if isinstance(x, str):
        return json.dumps(x)  # a JSON string is a valid TOML basic string
    if isinstance(x, list):
        return "[" + ", ".join(_toml_value(e) for e in x) + "]"
    raise TypeError(type(x))


def to_toml(doc, prefix=""):
    """Minimal TOML writer for the vehicle file's shape (tables of scalars / lists)."""
    lines = [f"{k} = {_toml_value(x)}" for k, x in doc.items() if not isinstance(x, dict)]
    for k, x in doc.items():
        if isinstance(x, dict):
            name = f"{prefix}{k}"
            lines.append(f"\n[{name}]")
            lines.append(to_toml(x, name + "."))
    return "\n".join(lines)
