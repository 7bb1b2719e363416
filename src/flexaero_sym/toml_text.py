"""TOML text from plain data (the standard library reads TOML but does not write it).

Nested tables, arrays of tables, strings, numbers (``nan``/``inf`` included), booleans and
arrays of them; ``None`` values are left out (TOML has no null).  A comment may follow any
key (``flexaero config`` writes each key's unit and meaning there).

Examples
--------
>>> print(dumps({"body": {"mass": 500.0}, "booms": [{"length": 10.0}]},
...             comments={"body.mass": "kg, hub mass"}), end="")
<BLANKLINE>
[body]
mass = 500.0  # kg, hub mass
<BLANKLINE>
[[booms]]
length = 10.0
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Callable, Mapping

__all__ = ["dumps"]

_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def _key(key: str) -> str:
    return key if _BARE_KEY.match(key) else json.dumps(key)


def _value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)  # a JSON string is a valid TOML basic string
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {value!r} as TOML")


def dumps(data: Mapping, comments: Mapping[str, str] | Callable[[str], str | None] | None = None) -> str:
    """TOML text of nested tables, arrays of tables and arrays of numbers.

    Parameters
    ----------
    data : Mapping
        Plain data: mappings, lists of mappings (arrays of tables), numbers, strings,
        booleans and lists of them; ``None`` values are left out.
    comments : Mapping or callable, optional
        The comment after a key, by its dotted path without indices (``"body.mass"``,
        ``"booms.length"`` for every ``[[booms]]`` table); a callable receives the path
        and returns the comment or ``None``.  A table's own comment (``"body"``) goes
        above its header.

    Returns
    -------
    str
        The TOML text, ending with a newline.

    Examples
    --------
    >>> dumps({"a": 1, "b": [1.0, float("inf")]})
    'a = 1\\nb = [1.0, inf]\\n'
    """
    lookup = comments if callable(comments) else (comments or {}).get
    lines: list[str] = []

    def is_tables(v):
        return isinstance(v, list) and v and all(isinstance(e, Mapping) for e in v)

    def header(text, path):
        note = lookup(path)
        lines.append("")
        if note:
            lines.append(f"# {note}")
        lines.append(text)

    def emit(table: Mapping, prefix: str, path: str):
        for key, value in table.items():
            if value is None or isinstance(value, Mapping) or is_tables(value):
                continue
            line = f"{_key(key)} = {_value(value)}"
            note = lookup(f"{path}.{key}" if path else key)
            lines.append(f"{line}  # {note}" if note else line)
        for key, value in table.items():
            name = f"{prefix}.{_key(key)}" if prefix else _key(key)
            sub = f"{path}.{key}" if path else key
            if isinstance(value, Mapping):
                header(f"[{name}]", sub)
                emit(value, name, sub)
            elif is_tables(value):
                for i, entry in enumerate(value):
                    header(f"[[{name}]]", sub if i == 0 else "")
                    emit(entry, name, sub)

    emit(data, "", "")
    return "\n".join(lines) + "\n"
