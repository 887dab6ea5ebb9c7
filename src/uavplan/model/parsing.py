"""Bounded parsing of the project's documents (scenarios, bench configs): YAML with
duplicate keys refused, JSON, TOML, each limited in size, nesting and number of values
before anything is validated, every problem one line with its line:column (docs/model.md,
"Scenario")."""

from __future__ import annotations

import re
from collections.abc import Hashable
from pathlib import Path
from typing import Any

import yaml

from uavplan.errors import ScenarioError, short_repr
from uavplan.model.files import LARGEST_NUMBER, NumberTooLargeError, parse_json

__all__ = ["MAX_DEPTH", "MAX_SCENARIO_BYTES", "MAX_VALUES", "parse_document", "parse_yaml_value"]

#: Largest scenario document read (bytes): anything bigger is refused before it is parsed.
MAX_SCENARIO_BYTES = 8 * 2**20
#: Deepest nesting of lists and mappings in a document (a scenario needs 5 levels).
MAX_DEPTH = 32
#: Most values (scalars, lists, mappings) in a document, a YAML alias counted at every use: a
#: "billion laughs" document is refused while its aliases are composed, before it grows.
MAX_VALUES = 250_000


class _TooLarge(yaml.YAMLError):
    """A YAML document past MAX_DEPTH or MAX_VALUES, with where it happened."""

    def __init__(self, problem: str, mark: yaml.Mark) -> None:
        super().__init__(problem)
        self.problem = problem
        self.mark = mark


class _UniqueKeyLoader(yaml.SafeLoader):
    """A YAML SafeLoader that refuses a key repeated in one mapping, nesting deeper than
    MAX_DEPTH, and a document that expands to more than MAX_VALUES values.

    The expansion is counted while the document is composed, each alias adding the size of
    the node it names, so an alias bomb stops at MAX_VALUES values, long before it grows.
    """

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._depth = 0
        self._expanded = 0
        self._sizes: dict[int, int] = {}

    def compose_node(self, parent: yaml.Node | None, index: Any) -> yaml.Node:
        mark = self.peek_event().start_mark
        if self.check_event(yaml.AliasEvent):
            node = super().compose_node(parent, index)
            if id(node) not in self._sizes:
                raise _TooLarge("an alias refers to a node that contains it", mark)
            self._count(self._sizes[id(node)], mark)
            return node
        self._depth += 1
        if self._depth > MAX_DEPTH:
            raise _TooLarge(f"nesting deeper than {MAX_DEPTH} levels", mark)
        self._count(1, mark)
        node = super().compose_node(parent, index)
        self._depth -= 1
        children: list[yaml.Node] = []
        if isinstance(node, yaml.SequenceNode):
            children = node.value
        elif isinstance(node, yaml.MappingNode):
            children = [child for pair in node.value for child in pair]
        self._sizes[id(node)] = 1 + sum(self._sizes[id(child)] for child in children)
        return node

    def _count(self, values: int, mark: yaml.Mark) -> None:
        self._expanded += values
        if self._expanded > MAX_VALUES:
            raise _TooLarge(f"the document expands to more than {MAX_VALUES:,} values "
                            "(an alias counts at every use)", mark)


def _construct_unique_mapping(loader: _UniqueKeyLoader, node: yaml.MappingNode, deep: bool = False
                              ) -> dict[Any, Any]:
    loader.flatten_mapping(node)
    mapping: dict[Any, Any] = {}
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if not isinstance(key, Hashable):
            raise yaml.constructor.ConstructorError(
                None, None, f"a key must be a name or a number, not {type(key).__name__}",
                key_node.start_mark)
        if key in mapping:
            mark = key_node.start_mark
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {short_repr(key)}", mark)
        mapping[key] = loader.construct_object(value_node, deep=deep)
    return mapping


_UniqueKeyLoader.add_constructor(
    yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_unique_mapping)


def _construct_float_sized_int(loader: _UniqueKeyLoader, node: yaml.ScalarNode) -> int:
    """A YAML integer, refused where it is written when no float can hold it
    (:func:`~uavplan.model.files.float_sized_int`)."""
    value = loader.construct_yaml_int(node)
    if abs(value) > LARGEST_NUMBER:
        raise _TooLarge(str(NumberTooLargeError(node.value.replace("_", ""))), node.start_mark)
    return value


_UniqueKeyLoader.add_constructor("tag:yaml.org,2002:int", _construct_float_sized_int)
#: The numbers with an exponent that YAML 1.1, PyYAML's, reads as strings and YAML 1.2 and
#: JSON read as numbers: ``1e-6``, ``2e1``, ``1.5e3``, ``3.E+2`` (with the underscores PyYAML
#: allows in every number). Tried after PyYAML's own float pattern. A name such as 1e5 is
#: then a number, as in YAML 1.2: quoted, "1e5", it stays a name.
_EXPONENT_FLOAT = re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$")
_UniqueKeyLoader.add_implicit_resolver("tag:yaml.org,2002:float", _EXPONENT_FLOAT,
                                       list("-+0123456789."))


def parse_yaml_value(text: str) -> Any:
    """One YAML value, read as scenario documents are (``1e-6`` a number, duplicate keys
    refused): what ``--set KEY=VALUE`` takes. Raises yaml.YAMLError."""
    return _UniqueKeyLoader(text).get_single_data()


def _parse_yaml(text: str, source: str) -> Any:
    loader = None
    try:
        loader = _UniqueKeyLoader(text)
        return loader.get_single_data()
    except _TooLarge as exc:
        where = f"{exc.mark.line + 1}:{exc.mark.column + 1}"
        raise ScenarioError(f"{source}:{where}", "", exc.problem) from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f"{mark.line + 1}:{mark.column + 1}" if mark else "?"
        problem = " ".join(str(exc.problem or exc).split())
        raise ScenarioError(f"{source}:{where}", "", f"YAML syntax: {problem}") from None
    except yaml.YAMLError as exc:
        raise ScenarioError(source, "", f"YAML syntax: {' '.join(str(exc).split())}") from None
    except (ValueError, TypeError) as exc:
        raise ScenarioError(source, "", f"YAML value: {short_repr(str(exc), 120)}") from None
    finally:
        if loader is not None:
            loader.dispose()


def _parse_json(text: str, source: str) -> Any:
    """A scenario document's JSON: a key repeated in one object is refused, as in YAML."""
    return parse_json(text, source, unique_keys=True,
                      too_deep=f"nesting deeper than {MAX_DEPTH} levels")


_TOML_WHERE = re.compile(r"\s*\(at (?:line (\d+), column (\d+)|end of document)\)\s*$")


def _parse_toml(text: str, source: str) -> Any:
    """A scenario document's TOML (tomllib, imported here since most scenarios are YAML)."""
    import tomllib

    try:
        document = tomllib.loads(text)
    except ValueError as exc:
        if not isinstance(exc, tomllib.TOMLDecodeError):
            raise ScenarioError(source, "", f"TOML value: {short_repr(str(exc), 120)}"
                                ) from None
        message = str(exc)
        match = _TOML_WHERE.search(message)
        where = ""
        if match:
            message = message[: match.start()]
            if match.group(1):
                where = f":{match.group(1)}:{match.group(2)}"
            else:
                lines = text.split("\n")
                where = f":{len(lines)}:{len(lines[-1]) + 1}"
        raise ScenarioError(f"{source}{where}", "", f"TOML syntax: {message}") from None
    field, value = _integer_beyond_floats(document)
    if field is not None:
        raise ScenarioError(source, field, str(NumberTooLargeError(str(value))))
    return document


def _integer_beyond_floats(document: Any) -> tuple[str | None, int]:
    """The field and value of an integer no float holds in a parsed document (TOML reads
    integers of any size and has no hook for them), or (None, 0)."""
    stack: list[tuple[str, Any]] = [("", document)]
    while stack:
        field, value = stack.pop()
        if isinstance(value, dict):
            stack.extend((f"{field}.{key}" if field else str(key), item)
                         for key, item in value.items())
        elif isinstance(value, list):
            stack.extend((f"{field}[{i}]", item) for i, item in enumerate(value))
        elif isinstance(value, int) and abs(value) > LARGEST_NUMBER:
            return field, value
    return None, 0


def parse_document(path: Path, text: str) -> Any:
    """Parse YAML, JSON or TOML by the file's suffix; syntax errors carry line:column.

    A document over MAX_SCENARIO_BYTES, nested deeper than MAX_DEPTH or holding more than
    MAX_VALUES values is refused with one line, at a cost bounded by those limits.
    """
    source = str(path)
    suffix = path.suffix.lower()
    parsers = {".json": _parse_json, ".toml": _parse_toml, ".yaml": _parse_yaml,
               ".yml": _parse_yaml}
    if suffix not in parsers:
        raise ScenarioError(source, "", "unknown scenario format: use .yaml, .yml, .json or "
                            ".toml", suffix or path.name)
    if len(text) > MAX_SCENARIO_BYTES:
        raise ScenarioError(source, "", f"the document is over the limit of "
                            f"{MAX_SCENARIO_BYTES // 2**20} MiB", f"{len(text):,} characters")
    try:
        data = parsers[suffix](text, source)
    except RecursionError:
        raise ScenarioError(source, "", f"nesting deeper than {MAX_DEPTH} levels") from None
    _check_document_size(data, source)
    return data


def _check_document_size(data: Any, source: str) -> None:
    """Refuse a parsed document nested deeper than MAX_DEPTH or with over MAX_VALUES values
    (shared values counted at every use); the walk stops at the first limit passed."""
    stack = [(data, 1)]
    values = 0
    while stack:
        value, depth = stack.pop()
        values += 1
        if values > MAX_VALUES:
            raise ScenarioError(source, "", f"the document holds more than {MAX_VALUES:,} "
                                "values")
        if depth > MAX_DEPTH:
            raise ScenarioError(source, "", f"nesting deeper than {MAX_DEPTH} levels")
        if isinstance(value, dict):
            values += len(value)  # the keys, as the YAML composer counts them
            stack.extend((child, depth + 1) for child in value.values())
        elif isinstance(value, list):
            stack.extend((child, depth + 1) for child in value)
