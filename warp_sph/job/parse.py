"""Reading a job: TOML tables into the dataclasses of :mod:`warp_sph.job.schema`, every key checked before any work."""

from __future__ import annotations

import dataclasses
import difflib
import math
import sys
from pathlib import Path
from typing import Any

from warp_sph.errors import InputError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover (Python 3.10)
    import tomli as tomllib


def _fields(cls: type) -> dict[str, dataclasses.Field]:
    return {f.name: f for f in dataclasses.fields(cls)}


def _where(path: str, name: str) -> str:
    return f"{path}.{name}" if path else name


def _number(value: Any, where: str, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f"{where} = {value!r}: give a number{f' [{unit}]' if unit else ''}.")
    return float(value)


def check_range(value: float, where: str, md: dict[str, Any]) -> None:
    """InputError when ``value`` lies outside the key's allowed range, saying what is allowed."""
    lo, hi = md.get("lo"), md.get("hi")
    unit = f" {md['unit']}" if md.get("unit") not in ("", "-", None) else ""
    if math.isnan(value):
        raise InputError(f"{where} = nan: give a number.")
    bad_lo = lo is not None and (value < lo or (md.get("lo_open") and value == lo))
    bad_hi = hi is not None and (value > hi or (md.get("hi_open") and value == hi))
    if not (bad_lo or bad_hi):
        return
    doc = md.get("doc", "")
    first = doc.split(". ")[0].split(":")[0].split(" (")[0].rstrip(".")
    if first[:2].istitle():
        first = first[0].lower() + first[1:]
    what = f" ({first})" if first else ""
    if lo == 0 and md.get("lo_open") and hi is None:
        noun = {"m": "length", "s": "time", "-": "factor", "m/s": "speed", "Pa": "stress", "min": "time"}.get(
            md.get("unit", ""), "number"
        )
        raise InputError(f"{where} = {value:g} must be a positive {noun}{f' in{unit}' if unit else ''}{what}.")
    left = "" if lo is None else ("(" if md.get("lo_open") else "[") + f"{lo:g}"
    right = "" if hi is None else f"{hi:g}" + (")" if md.get("hi_open") else "]")
    if lo is not None and hi is not None:
        allowed = f"in {left}, {right}"
    elif lo is not None:
        allowed = (">" if md.get("lo_open") else ">=") + f" {lo:g}"
    else:
        allowed = ("<" if md.get("hi_open") else "<=") + f" {hi:g}"
    raise InputError(f"{where} = {value:g}{unit} is out of range: it must be {allowed}{unit}{what}.")


def convert(value: Any, f: dataclasses.Field, where: str) -> Any:
    """A TOML value for field ``f`` checked and converted (tuples for vectors, floats for numbers)."""
    md = f.metadata
    kind, unit, choices = md["kind"], md["unit"], md.get("choices")
    if kind == "table":
        if not isinstance(value, dict):
            raise InputError(f"{where} must be a table ([{where}] or {where} = {{...}}), not {value!r}.")
        return from_dict(md["item"], value, where)
    if kind == "tables":
        if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
            raise InputError(f"{where} must be an array of tables ([[{where}]] for each), not {value!r}.")
        return [from_dict(md["item"], v, f"{where}[{i}]") for i, v in enumerate(value)]
    if kind == "float":
        x = _number(value, where, unit)
        check_range(x, where, md)
        return x
    if kind == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            raise InputError(
                f"{where} = {value!r}: give a whole number{f' [{unit}]' if unit not in ('', '-') else ''}."
            )
        check_range(value, where, md)
        return value
    if kind == "bool":
        if not isinstance(value, bool):
            raise InputError(f"{where} = {value!r}: give true or false.")
        return value
    if kind == "str":
        if not isinstance(value, str):
            raise InputError(f'{where} = {value!r}: give a string in quotes, e.g. {where.split(".")[-1]} = "...".')
        if choices is not None and value not in choices:
            near = difflib.get_close_matches(value, choices, n=1)
            hint = f" (did you mean '{near[0]}'?)" if near else ""
            raise InputError(f"{where} = '{value}' is not allowed{hint}: use one of {', '.join(choices)}.")
        return value
    if kind == "strs":
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            raise InputError(f'{where} = {value!r}: give a list of strings, e.g. ["x", "y"].')
        for v in value:
            if choices is not None and v not in choices:
                raise InputError(f"{where}: '{v}' is not allowed: use any of {', '.join(choices)}.")
        if len(set(value)) != len(value):
            raise InputError(f"{where} = {value!r} lists an entry twice.")
        return list(value)
    if kind == "vec3":
        if not (isinstance(value, list) and len(value) == 3):
            raise InputError(f"{where} = {value!r}: give 3 numbers [x, y, z]{f' [{unit}]' if unit else ''}.")
        return tuple(_number(v, where, unit) for v in value)
    if kind == "floats":
        if not isinstance(value, list):
            raise InputError(f"{where} = {value!r}: give a list of numbers [{unit}].")
        return [_number(v, where, unit) for v in value]
    if kind == "vec3s":
        if not isinstance(value, list) or not all(isinstance(v, list) and len(v) == 3 for v in value):
            raise InputError(f"{where} = {value!r}: give a list of [x, y, z] rows [{unit}].")
        return [tuple(_number(x, where, unit) for x in v) for v in value]
    raise AssertionError(kind)  # pragma: no cover


def from_dict(cls: type, data: dict[str, Any], path: str = "") -> Any:
    """An instance of dataclass ``cls`` from a TOML table: an unknown key is refused with its path and the closest
    valid key, a wrong type or a value out of range with what is allowed."""
    fields = _fields(cls)
    kwargs = {}
    for name, value in data.items():
        where = _where(path, name)
        if name not in fields:
            near = difflib.get_close_matches(name, list(fields), n=1, cutoff=0.5)
            hint = f"; did you mean '{_where(path, near[0])}'?" if near else ""
            valid = ", ".join(fields)
            raise InputError(f"unknown key '{where}'{hint} (valid keys{f' of [{path}]' if path else ''}: {valid}).")
        kwargs[name] = convert(value, fields[name], where)
    return cls(**kwargs)


def read_toml(path: str | Path) -> dict[str, Any]:
    """The tables of a TOML file, with a message naming the file and line on a syntax error."""
    p = Path(path)
    if not p.is_file():
        raise InputError(f"job file '{path}' not found: give the path of a .toml job, e.g. scenes/plate_forging.toml.")
    try:
        return tomllib.loads(p.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"job file '{path}' is not valid TOML: {exc}.") from exc
    except UnicodeDecodeError as exc:
        raise InputError(f"job file '{path}' is not a text file ({exc.reason}).") from exc


def apply_setting(data: dict[str, Any], assignment: str) -> None:
    """Apply one ``--set KEY=VALUE`` to the TOML tables ``data`` in place: KEY a dotted path (an array of tables by
    index or by its entries' ``name``, e.g. ``dies.top.contact`` or ``dies.0.mu``), VALUE a TOML value (a bare word
    is taken as a string)."""
    if "=" not in assignment:
        raise InputError(f"--set '{assignment}': write KEY=VALUE, e.g. --set solver.reference_interval=1.")
    dotted, text = (s.strip() for s in assignment.split("=", 1))
    try:
        value = tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        value = text
    _assign(data, dotted.split("."), value, dotted)


def _assign(node: Any, parts: list[str], value: Any, dotted: str) -> None:
    part = parts[0]
    if isinstance(node, list):
        if part == "*":
            targets = node
        elif part.isdigit() and int(part) < len(node):
            targets = [node[int(part)]]
        else:
            targets = [t for t in node if isinstance(t, dict) and t.get("name") == part]
        if not targets or len(parts) == 1:
            names = [t.get("name", str(k)) for k, t in enumerate(node) if isinstance(t, dict)]
            raise InputError(f"--set {dotted}: name an entry of the array by its name, index or * (entries: {names}).")
        for t in targets:
            _assign(t, parts[1:], value, dotted)
        return
    if not isinstance(node, dict):
        raise InputError(f"--set {dotted}: '{part}' is not inside a table.")
    if len(parts) == 1:
        node[part] = value
    else:
        _assign(node.setdefault(part, {}), parts[1:], value, dotted)
