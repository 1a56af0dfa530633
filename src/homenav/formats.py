"""One safe, bounded reader for the YAML, JSON and TOML documents homenav reads.

Used by the ROS map YAML reader, the HouseExpo JSON reader and the scenario loader. What it
guarantees, whatever the bytes of the file:

* no code runs: YAML goes through PyYAML's safe constructors only (a ``!!python/...`` tag is an
  error, never a call);
* the file is at most :func:`homenav.limits.max_document_bytes` bytes (``HOMENAV_MAX_DOCUMENT_BYTES``);
* it nests at most :data:`homenav.limits.MAX_DOCUMENT_DEPTH` deep (no ``RecursionError``);
* YAML aliases cannot expand it beyond as many values as that byte limit: the composed document
  is counted with every alias expanded, *before* anything is built, so a "billion laughs" file
  (aliases of aliases, or merge keys of merge keys) is refused in microseconds instead of
  growing without end; a self-referencing alias is refused the same way;
* a number is at most :data:`homenav.limits.MAX_NUMBER_CHARS` characters and an integer fits a
  double's range (so ``math.isfinite`` and ``float()`` never overflow on it, and Python's
  4,300-digit integer limit is never reached);
* every failure is one :class:`~homenav.errors.MapFormatError` whose one-line message names the
  file and, where the parser knows it, the line.

Cost: linear in the file size. PyYAML's pure-Python parser reads dense YAML (a long flow list) at
only 20-100 KB/s, hence the default limit of 64 KiB, which keeps every file under a few seconds;
homenav's own files are a few hundred bytes and the largest HouseExpo plan we have is 17 KB.

>>> read_document_text("a: [1, 2.5]\\nb: {c: x}\\n", "yaml")
{'a': [1, 2.5], 'b': {'c': 'x'}}
>>> read_document_text('{"a": 1}', "json")
{'a': 1}
>>> read_document_text("a = 1", "toml")
{'a': 1}
>>> read_document_text("a: &x [*x]", "yaml", "f.yaml")  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
homenav.errors.MapFormatError: f.yaml: the document expands to more than 65536 values through YAML aliases ...
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path
from typing import Any

import yaml

from homenav.errors import MapFormatError
from homenav.fileio import read_input
from homenav.limits import MAX_DOCUMENT_DEPTH, MAX_NUMBER_CHARS, max_document_bytes

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10: the declared tomli backport
    try:
        import tomli as tomllib  # type: ignore[no-redef]
    except ModuleNotFoundError:
        tomllib = None  # type: ignore[assignment]

KINDS = ("yaml", "json", "toml")
_SUFFIX_KIND = {".yaml": "yaml", ".yml": "yaml", ".json": "json", ".toml": "toml"}
#: Integers beyond this magnitude cannot become a finite double (and no homenav value needs them).
_INT_LIMIT = 2**1023
_ENV = "HOMENAV_MAX_DOCUMENT_BYTES"


class _Refused(Exception):
    """A document broke one of the bounds; carries the message (and line, if known)."""

    def __init__(self, message: str, line: int | None = None):
        super().__init__(message)
        self.line = line


def kind_of(path: str | os.PathLike) -> str | None:
    """``"yaml"``, ``"json"`` or ``"toml"`` from a file suffix, or None.

    >>> kind_of("a/b.YML")
    'yaml'
    """
    return _SUFFIX_KIND.get(Path(path).suffix.lower())


def read_document(path: str | os.PathLike, kind: str | None = None) -> Any:
    """Parse the file ``path`` as ``kind`` (default: from its suffix) within the bounds above.

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    kind : {"yaml", "json", "toml"}, optional
        The format; default from the suffix (``.yaml``/``.yml``, ``.json``, ``.toml``).

    Returns
    -------
    object
        The document: dicts, lists, strings, numbers, booleans, None (YAML may add dates, sets
        and bytes, through its safe tags).

    Raises
    ------
    MapFormatError
        The file is missing, unreadable, too large, not UTF-8, not valid, or breaks a bound.
    """
    p = Path(path)
    kind = kind or kind_of(p)
    if kind not in KINDS:
        raise MapFormatError(
            p, f"unknown document format {p.suffix or '(none)'!r}; use .yaml, .json or .toml"
        )
    data = read_input(p, max_document_bytes(), _ENV)
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise MapFormatError(p, f"not UTF-8 text (invalid byte at position {e.start})") from None
    return read_document_text(text, kind, p)


def read_document_text(text: str, kind: str, path: str | os.PathLike = "<document>") -> Any:
    """Parse ``text`` as ``kind`` within the bounds above; errors name ``path``.

    Parameters
    ----------
    text : str
        The document.
    kind : {"yaml", "json", "toml"}
        Its format.
    path : str or os.PathLike
        Named in error messages.

    Returns
    -------
    object
        The parsed document.

    Raises
    ------
    MapFormatError
        The text is too long, not valid ``kind``, or breaks a bound.
    """
    limit = max_document_bytes()
    if len(text) > limit:
        raise MapFormatError(path, f"larger than the limit of {limit} characters (set {_ENV} to raise it)")
    name = kind.upper()
    try:
        if kind == "yaml":
            doc = _load_yaml(text, limit)
        elif kind == "json":
            doc = json.loads(text, parse_int=_json_int, parse_float=_json_float)
        elif kind == "toml":
            if tomllib is None:
                raise _Refused("reading TOML on Python 3.10 needs the tomli package (pip install tomli)")
            doc = tomllib.loads(text)
        else:
            raise ValueError(f"unknown document kind {kind!r}")
    except _Refused as e:
        raise MapFormatError(path, str(e), line=e.line) from None
    except RecursionError:
        raise MapFormatError(path, f"not valid {name}: nested too deeply") from None
    except yaml.YAMLError as e:
        msg, line = _yaml_problem(e)
        raise MapFormatError(path, f"not valid YAML: {msg}", line=line) from None
    except json.JSONDecodeError as e:
        raise MapFormatError(path, f"not valid JSON: {_cut(e.msg)}", line=e.lineno) from None
    except (ValueError, OverflowError, TypeError) as e:
        # tomllib's errors are ValueErrors; PyYAML's constructors raise ValueError for an
        # impossible date (2001-02-30) and TypeError for an unhashable key
        raise MapFormatError(path, f"not valid {name}: {_one_line(e)}") from None
    try:
        _check_tree(doc, limit)
    except _Refused as e:
        raise MapFormatError(path, str(e)) from None
    return doc


def _one_line(exc: BaseException) -> str:
    text = str(exc) or type(exc).__name__
    if "integer string conversion" in text:
        return "an integer has too many digits"
    return _cut(text)


# -------------------------------------------------------------------------------------------- JSON
def _json_int(s: str) -> int:
    if len(s) > MAX_NUMBER_CHARS:
        raise _Refused(f"a number has more than {MAX_NUMBER_CHARS} characters")
    return int(s)


def _json_float(s: str) -> float:
    if len(s) > MAX_NUMBER_CHARS:
        raise _Refused(f"a number has more than {MAX_NUMBER_CHARS} characters")
    return float(s)


# -------------------------------------------------------------------------------------------- YAML
class _BoundedLoader(yaml.SafeLoader):
    """PyYAML's SafeLoader with a depth bound while composing and an expansion count before
    constructing (see the module doc)."""

    def __init__(self, stream: str, budget: int):
        super().__init__(stream)
        self._depth = 0
        self._budget = budget

    def compose_node(self, parent, index):  # type: ignore[no-untyped-def]
        self._depth += 1
        try:
            if self._depth > MAX_DOCUMENT_DEPTH:
                mark = self.peek_event().start_mark
                raise _Refused(f"nested deeper than {MAX_DOCUMENT_DEPTH} levels", line=mark.line + 1)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def get_single_node(self):  # type: ignore[no-untyped-def]
        node = super().get_single_node()
        if node is not None:
            _count_expanded(node, self._budget)
        return node

    def construct_yaml_int(self, node):  # type: ignore[no-untyped-def]
        _check_number_text(node)
        return super().construct_yaml_int(node)

    def construct_yaml_float(self, node):  # type: ignore[no-untyped-def]
        _check_number_text(node)
        return super().construct_yaml_float(node)


_BoundedLoader.add_constructor("tag:yaml.org,2002:int", _BoundedLoader.construct_yaml_int)
_BoundedLoader.add_constructor("tag:yaml.org,2002:float", _BoundedLoader.construct_yaml_float)


def _check_number_text(node: yaml.Node) -> None:
    # YAML 1.1 sexagesimal numbers ("1:2:3...") are built digit group by digit group: a long one
    # would take quadratic time, a long plain one would pass Python's 4,300-digit limit
    if len(node.value) > MAX_NUMBER_CHARS:
        raise _Refused(f"a number has more than {MAX_NUMBER_CHARS} characters", line=node.start_mark.line + 1)


def _count_expanded(root: yaml.Node, budget: int) -> None:
    """Count ``root``'s nodes with every alias expanded, stopping at ``budget`` (cycles too)."""
    count = 0
    stack = [root]
    while stack:
        node = stack.pop()
        count += 1
        if count > budget:
            raise _Refused(
                f"the document expands to more than {budget} values through YAML aliases "
                f"(set {_ENV} to raise the limit)"
            )
        if isinstance(node, yaml.MappingNode):
            for k, v in node.value:
                stack.append(k)
                stack.append(v)
        elif isinstance(node, yaml.SequenceNode):
            stack.extend(node.value)


def _load_yaml(text: str, budget: int) -> Any:
    loader = _BoundedLoader(text, budget)
    try:
        return loader.get_single_data()
    finally:
        loader.dispose()


_WS = re.compile(r"\s+")


def _yaml_problem(e: yaml.YAMLError) -> tuple[str, int | None]:
    """A one-line description and the 1-based line of a PyYAML error."""
    if isinstance(e, yaml.reader.ReaderError):
        ch = e.character
        code = f"#x{ch:04x}" if isinstance(ch, int) else repr(ch)
        return f"{e.reason} (character {code} at position {e.position})", None
    if isinstance(e, yaml.MarkedYAMLError):
        text = e.problem or e.context or "malformed"
        mark = e.problem_mark or e.context_mark
        return _cut(text), None if mark is None else mark.line + 1
    return _cut(str(e)), None


def _cut(text: str, limit: int = 200) -> str:
    """One line of at most ``limit`` characters (PyYAML quotes whole tokens, a fuzzed one is long)."""
    text = _WS.sub(" ", text).strip()
    return text if len(text) <= limit else text[: limit - 3] + "..."


# ------------------------------------------------------------------------------------- every format
def _check_tree(doc: Any, budget: int) -> None:
    """Depth, size (with shared references counted each time) and number range of a parsed document."""
    count = 0
    stack: list[tuple[Any, int]] = [(doc, 1)]
    while stack:
        value, depth = stack.pop()
        count += 1
        if count > budget:
            raise _Refused(f"the document holds more than {budget} values (set {_ENV} to raise the limit)")
        if depth > MAX_DOCUMENT_DEPTH:
            raise _Refused(f"nested deeper than {MAX_DOCUMENT_DEPTH} levels")
        if isinstance(value, dict):
            for k, v in value.items():
                stack.append((k, depth + 1))
                stack.append((v, depth + 1))
        elif isinstance(value, (list, tuple, set, frozenset)):
            stack.extend((v, depth + 1) for v in value)
        elif isinstance(value, int) and not isinstance(value, bool) and abs(value) >= _INT_LIMIT:
            raise _Refused("an integer is too large (beyond the range of a double)")
