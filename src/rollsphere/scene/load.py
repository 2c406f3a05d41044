"""Scene files (docs/methods.md §11): YAML reading, ``--set`` overrides, validation against
``schema.yaml`` (every key, its default and its allowed range) and the filling of defaults.
Every problem with the input raises ``SceneError`` whose message is one line naming the key and
what is allowed."""
from __future__ import annotations

import copy
import math
import re
from functools import lru_cache
from importlib import resources
from pathlib import Path

import jsonschema
import yaml


class SceneError(ValueError):
    """Bad scene input; ``str()`` is one line."""


class _Loader(yaml.SafeLoader):
    """YAML loader that reads 1e6 and 3e-3 as numbers (YAML 1.2), as users expect."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
    |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
    |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
    |[-+]?\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN))$""", re.X),
    list("-+0123456789."))


def yaml_load(text: str):
    try:
        return yaml.load(text, Loader=_Loader)
    except ValueError as exc:  # e.g. an integer of more than 4300 digits (Python's limit)
        raise yaml.YAMLError(str(exc)) from None


@lru_cache(maxsize=1)
def schema() -> dict:
    text = resources.files("rollsphere.scene").joinpath("schema.yaml").read_text()
    return yaml.safe_load(text)


def _short(value, limit: int = 60) -> str:
    """repr of a value, cut to ``limit`` characters (messages stay one readable line)."""
    text = " ".join(repr(value).split())
    return text if len(text) <= limit else text[:limit - 3] + "..."


def parse_override(item: str) -> tuple[list, object]:
    """``a.b.0.c=value`` -> (['a', 'b', 0, 'c'], value parsed as YAML)."""
    if "=" not in item:
        raise SceneError(f"--set {_short(item)}: expected key.path=value")
    key, _, text = item.partition("=")
    path = [int(p) if re.fullmatch(r"[0-9]+", p) else p for p in key.strip().split(".")]
    if not key.strip() or any(p == "" for p in path):
        raise SceneError(f"--set {_short(item)}: empty key")
    try:
        value = yaml_load(text)
    except yaml.YAMLError:
        raise SceneError(f"--set {key}: value {_short(text)} is not valid YAML") from None
    return path, value


def apply_override(data: dict, path: list, value) -> None:
    node = data
    for depth, part in enumerate(path[:-1]):
        nxt = path[depth + 1]
        if isinstance(node, list):
            if not isinstance(part, int) or part >= len(node):
                raise SceneError(f"--set {_dotted(path)}: no list item {part}")
            node = node[part]
            continue
        if not isinstance(node, dict):
            raise SceneError(f"--set {_dotted(path)}: {_dotted(path[:depth]) or 'the scene'} is "
                             f"{_short(node)}, not a mapping or a list")
        part = str(part)  # a key of a mapping is a name, even when it is made of digits
        if part not in node or node[part] is None:
            node[part] = [] if isinstance(nxt, int) else {}
        node = node[part]
    last = path[-1]
    if isinstance(node, list):
        if not isinstance(last, int) or last > len(node):
            raise SceneError(f"--set {_dotted(path)}: no list item {last}")
        if last == len(node):
            node.append(value)
        else:
            node[last] = value
    elif isinstance(node, dict):
        node[str(last)] = value
    else:
        raise SceneError(f"--set {_dotted(path)}: {_dotted(path[:-1])} is {_short(node)}, not a "
                         f"mapping or a list")


def _dotted(path) -> str:
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out or "(top level)"


def read_scene_file(path) -> dict:
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise SceneError(f"scene {path}: cannot read ({exc.strerror or exc})") from None
    try:
        data = yaml_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark else ""
        raise SceneError(f"scene {path}: not valid YAML{where}") from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise SceneError(f"scene {path}: the top level must be a mapping of keys")
    return data


_PLAIN = (str, bool, int, float, type(None))


# the magnitudes the solver computes with: squares, cubes and quotients of a few such numbers stay
# far from the float range (1e-308 to 1e308); nothing physical in a scene needs more
MAX_MAGNITUDE = 1e100
MIN_MAGNITUDE = 1e-100


def check_plain(data, context: str = "") -> None:
    """Every value of a scene (file and ``--set`` overrides) a plain YAML/JSON value, checked once
    before the schema: mappings with names as keys, lists, strings, booleans, null, and finite
    numbers, of magnitude 0 or within [1e-100, 1e100]. JSON-schema range checks let NaN through
    (every comparison with NaN is false), and infinity or an integer too large for a float would
    fail later in arithmetic; here each is one line naming the dotted key
    (``driving.body_force[0]: nan is not a finite number``). ``context`` is added to the message
    (the resolved scene: ``in solver units``)."""
    _check_plain(data, [], set(), f" {context}" if context else "")


def _check_plain(node, path, seen, ctx):
    where = _dotted(path)
    if isinstance(node, (dict, list)):
        if id(node) in seen:
            raise SceneError(f"{where}: refers to itself (a recursive YAML alias)")
        seen = seen | {id(node)}
    if isinstance(node, dict):
        for key, value in node.items():
            if not isinstance(key, str):
                raise SceneError(f"{where}: key {_short(key)} is not a name (allowed: keys made of "
                                 f"letters; quote it)")
            _check_plain(value, path + [key], seen, ctx)
    elif isinstance(node, list):
        for n, value in enumerate(node):
            _check_plain(value, path + [n], seen, ctx)
    elif isinstance(node, float):
        if not math.isfinite(node):
            raise SceneError(f"{where}: {node!r}{ctx} is not a finite number (allowed: finite numbers)")
        if node != 0.0 and not MIN_MAGNITUDE <= abs(node) <= MAX_MAGNITUDE:
            raise SceneError(f"{where}: {node:.6g}{ctx} is out of range (allowed: 0 or a magnitude "
                             f"from {MIN_MAGNITUDE:g} to {MAX_MAGNITUDE:g})")
    elif isinstance(node, int) and not isinstance(node, bool):
        if abs(node) > MAX_MAGNITUDE:
            raise SceneError(f"{where}: an integer of {len(str(abs(node)))} digits{ctx} is out of "
                             f"range (allowed: a magnitude up to {MAX_MAGNITUDE:g})")
    elif not isinstance(node, _PLAIN):
        raise SceneError(f"{where}: {_short(node)} is a {type(node).__name__} (allowed: numbers, "
                         f"strings, booleans, lists and mappings; quote it to make it a string)")


def _allowed(err) -> str:
    v, s = err.validator, err.schema
    if v in ("minimum", "exclusiveMinimum", "maximum", "exclusiveMaximum"):
        parts = [f"{op} {s[key]:.6g}" for key, op in (("minimum", ">="), ("exclusiveMinimum", ">"),
                                                      ("maximum", "<="), ("exclusiveMaximum", "<"))
                 if key in s]
        return f"{_short(err.instance)} is out of range (allowed: {' and '.join(parts)})"
    if v == "type":
        return f"{_short(err.instance)} has the wrong type (allowed: {s['type']})"
    if v == "enum":
        return f"{_short(err.instance)} is not allowed (allowed: {', '.join(map(str, s['enum']))})"
    if v == "additionalProperties":
        extra = sorted(set(err.instance) - set(s.get("properties", {})))
        return (f"unknown key {_short(extra[0])} (allowed: {', '.join(s.get('properties', {}))})"
                if extra else err.message)
    if v == "required":
        return f"missing key ({err.message})"
    if v in ("minItems", "maxItems"):
        lo, hi = s.get("minItems"), s.get("maxItems")
        n = f"{lo}" if lo == hi else f"{lo or 0} to {hi if hi is not None else 'any'}"
        return f"needs {n} items, got {len(err.instance)}"
    if v == "oneOf":
        return f"{_short(err.instance)} is not allowed ({s.get('description', 'see the schema')})"
    return err.message


def validate(raw: dict) -> None:
    check_plain(raw)
    validator = jsonschema.Draft202012Validator(schema())
    errors = list(validator.iter_errors(raw))
    if errors:
        err = jsonschema.exceptions.best_match(errors)
        path = list(err.absolute_path)
        raise SceneError(" ".join(f"{_dotted(path)}: {_allowed(err)}".split()))


def fill_defaults(data, sch):
    """Fill the ``default`` values of the schema into a validated instance (returns a copy)."""
    data = copy.deepcopy(data)
    for branch in sch.get("oneOf", ()):  # the branch of the instance's kind (a number or an object)
        if branch.get("type") == "object" and isinstance(data, dict):
            return fill_defaults(data, branch)
    if sch.get("type") == "object" and isinstance(data, dict):
        for key, sub in sch.get("properties", {}).items():
            if key not in data and "default" in sub:
                data[key] = copy.deepcopy(sub["default"])
            if key in data:
                data[key] = fill_defaults(data[key], sub)
    elif sch.get("type") == "array" and isinstance(data, list) and isinstance(sch.get("items"), dict):
        data = [fill_defaults(item, sch["items"]) for item in data]
    return data
