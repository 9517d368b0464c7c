"""Config helpers shared by every package: the one validation path of every YAML file, finding a shipped file.

Each configuration file is described by a pydantic model deriving from :class:`ConfigModel`: strict types (a
number is an int or a float, never a bool or a string; an int is accepted where a float is expected), finite
floats, no unknown keys, cross-field rules as model validators. :func:`load_model` reads a file and validates it,
:func:`validate` validates content already read. Every problem of a file is reported at once, one line each as
``file:line: key.path: message``, in one :class:`ParameterError` (or the subclass a package passes).

ROS-free (``ament_index_python`` only when a colcon install has to be searched), so a ROS-free module or a node that
needs nothing else does not load rclpy or a physics package by importing these.
"""

from __future__ import annotations

import importlib.util
import types
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, ClassVar, NamedTuple, TypeVar

import yaml
from pydantic import AllowInfNan, BaseModel, ConfigDict, Strict, TypeAdapter, ValidationError

__all__ = ["ConfigModel", "Document", "FromList", "Marks", "ParameterError", "Problems", "load_model", "number",
           "read_document", "shipped_config", "validate"]

Model = TypeVar("Model", bound=BaseModel)

#: libyaml's parser where PyYAML was built with it (the same documents, 10x faster), else the pure-Python one.
_LOADER: type[yaml.SafeLoader] = getattr(yaml, "CSafeLoader", yaml.SafeLoader)

#: Marker for a tuple field, ``Annotated[tuple[float, float], FromList]``: YAML gives a list, its entries stay strict.
FromList = Strict(False)


class ParameterError(ValueError):
    """A parameter file or value is invalid; the message names the file, the line, the key and the problem.

    Attributes
    ----------
    problems : tuple of str
        One line per problem (``file:line: key.path: message``); the message is these lines joined.
    """

    def __init__(self, message: str, problems: tuple[str, ...] = ()) -> None:
        super().__init__(message)
        self.problems = problems or (message,)


class ConfigModel(BaseModel):
    """Base of every configuration schema: strict, finite, closed and immutable.

    Fields carry their YAML key as ``alias`` (with its unit suffix, e.g. ``l_f_h``) when it differs from the
    attribute name (``l_f``); a file must use the YAML keys, Python code may construct with either.
    """

    model_config = ConfigDict(strict=True, extra="forbid", allow_inf_nan=False, frozen=True, validate_by_alias=True,
                              validate_by_name=True)

    #: A file must give every key, also those with a default (the defaults are for code, equal to a shipped file).
    complete_in_file: ClassVar[bool] = False


@dataclass(frozen=True)
class Marks:
    """Line numbers (1-based) of the keys and list items of a YAML document (``yaml.compose`` of its text)."""

    node: yaml.Node | None

    def line(self, *path: Any) -> int | None:
        """Line of the deepest key or item of ``path`` that exists (the document's first line for ``()``)."""
        node = self.node
        line = None if node is None else node.start_mark.line + 1
        for key in path:
            if isinstance(node, yaml.MappingNode):
                found = next(((k, v) for k, v in node.value if k.value == str(key)), None)
                if found is None:
                    return line
                line, node = found[0].start_mark.line + 1, found[1]
            elif isinstance(node, yaml.SequenceNode) and isinstance(key, int) and key < len(node.value):
                node = node.value[key]
                line = node.start_mark.line + 1
            else:
                return line
        return line


class Document(NamedTuple):
    """A YAML file read: its content, the line marks of its keys and its text."""

    data: Any
    marks: Marks
    text: str


def read_document(file: Path, what: str, error: type[ParameterError] = ParameterError) -> Document:
    """Read a YAML file; ``error`` naming the file if it is unreadable or not YAML.

    Parameters
    ----------
    file : Path
    what : str
        What the file is, for the message (``"parameter file"``).
    error : type of ParameterError
        The exception raised.
    """
    try:
        text = file.read_text(encoding="utf-8")
    except OSError as failure:
        raise error(f"{file}: cannot read the {what} ({failure.strerror}); check the path") from failure
    except UnicodeDecodeError as failure:
        raise error(f"{file}: the {what} is not UTF-8 text (byte {failure.start}); save it as UTF-8") from failure
    try:
        # One parse, by libyaml where PyYAML has it: a design file's matrices took the pure-Python parser 0.4 s.
        loader = _LOADER(text)
        try:
            root = loader.get_single_node()
            duplicates = _duplicate_keys(root)
            if duplicates:
                # PyYAML keeps the last of repeated keys without a word; a repeated key is almost always a mistake.
                lines = [f"{file}:{line}: key '{key}' appears again (first at line {first})" for key, first, line in
                         duplicates]
                raise error("\n".join(lines), tuple(lines))
            return Document(None if root is None else loader.construct_document(root), Marks(root), text)
        finally:
            loader.dispose()
    except yaml.YAMLError as failure:
        raise error(f"{file}: not valid YAML: {failure}") from failure


def _duplicate_keys(node: yaml.Node | None) -> list[tuple[str, int, int]]:
    """(key, first line, repeated line) of every key that a mapping of the document repeats."""
    found: list[tuple[str, int, int]] = []
    if isinstance(node, yaml.MappingNode):
        seen: dict[str, int] = {}
        for key, value in node.value:
            line = key.start_mark.line + 1
            if isinstance(key, yaml.ScalarNode) and key.value in seen:
                found.append((key.value, seen[key.value], line))
            elif isinstance(key, yaml.ScalarNode):
                seen[key.value] = line
            found += _duplicate_keys(value)
    elif isinstance(node, yaml.SequenceNode):
        for item in node.value:
            found += _duplicate_keys(item)
    return found


def load_model(file: str | Path, schema: type[Model], what: str, error: type[ParameterError] = ParameterError) -> Model:
    """Read ``file`` and validate it against ``schema``: :func:`read_document` then :func:`validate`."""
    file = Path(file)
    document = read_document(file, what, error)
    return validate(document.data, schema, str(file), marks=document.marks, error=error)


def validate(data: Any, schema: type[Model], where: str, *, marks: Marks | None = None,
             error: type[ParameterError] = ParameterError, by_name: bool = False) -> Model:
    """Validate a mapping (a YAML file's content) against ``schema``, reporting every problem at once.

    Parameters
    ----------
    data : Any
        The content; anything but a mapping is refused.
    schema : type of ConfigModel
    where : str
        The source (a file name), first on every line of the message.
    marks : Marks, optional
        Line numbers of the source, added as ``where:line``.
    error : type of ParameterError
        The exception raised.
    by_name : bool
        Keys are attribute names (values from Python code or ROS parameters) instead of the YAML keys.

    Raises
    ------
    ParameterError
        Of type ``error``: one line per problem, ``where:line: key.path: message``, sorted by line.
    """
    if not isinstance(data, dict):
        raise error(f"{where}: expected a mapping with the keys {', '.join(_known(schema, (), by_name))}, "
                    f"got {type(data).__name__}")
    problems = Problems(where, data, marks)
    for loc in _absent(schema, data, (), by_name):
        problems.add("missing key", *loc)
    try:
        model = schema.model_validate(data, by_alias=not by_name, by_name=by_name)
    except ValidationError as failure:
        for entry in failure.errors():
            problems.add(_message(entry, schema, by_name), *[key for key in entry["loc"] if key != "[key]"])
    problems.check(error)
    return model


class Problems:
    """Problems found in one source, each located as ``where:line: key.path: message``, raised together.

    :func:`validate` reports a schema's problems with it; a loader uses it too for the checks a schema cannot
    make (those that need another file), so that they read the same.

    Parameters
    ----------
    where : str
        The source (a file name).
    data : Any
        Its content, to write a location as ``events[2].t_s`` (list index) or ``grid.harmonics.5`` (key).
    marks : Marks, optional
        Its line numbers.
    """

    def __init__(self, where: str, data: Any = None, marks: Marks | None = None) -> None:
        self.where, self.data, self.marks = where, data, marks
        self._found: list[tuple[int, str]] = []

    def add(self, message: str, *loc: Any) -> None:
        """Record ``message`` about the key or list item at ``loc`` (keys and indices; none: the whole source)."""
        line = None if self.marks is None else self.marks.line(*loc)
        path = _path(self.data, loc)
        text = f"{path}: {message}" if path else message
        self._found.append((line or 0, f"{self.where}:{line}: {text}" if line else f"{self.where}: {text}"))

    def check(self, error: type[ParameterError] = ParameterError) -> None:
        """Raise ``error`` with every problem recorded, sorted by line, if there is any."""
        if self._found:
            problems = tuple(text for _, text in sorted(self._found, key=lambda item: item[0]))
            raise error("\n".join(problems), problems)


_NUMBER = TypeAdapter(Annotated[float, Strict(), AllowInfNan(False)])


def number(value: Any, what: str, error: type[ParameterError] = ParameterError) -> float:
    """``value`` as a float, checked as a number in a file is (finite, not a bool); ``error`` naming ``what``."""
    try:
        return _NUMBER.validate_python(value)
    except ValidationError as failure:
        raise error(f"{what}: {_message(failure.errors()[0], None, False)}") from None


def _absent(schema: Any, data: Any, loc: tuple[Any, ...], by_name: bool) -> list[tuple[Any, ...]]:
    """Keys with a default that a :attr:`ConfigModel.complete_in_file` model at ``loc`` lacks in ``data``."""
    schema = _unwrap(schema)
    if not (isinstance(schema, type) and issubclass(schema, ConfigModel) and isinstance(data, dict)):
        return []
    found = []
    for name, field in schema.model_fields.items():
        key = name if by_name else field.alias or name
        if key in data:
            found += _absent(field.annotation, data[key], (*loc, key), by_name)
        elif schema.complete_in_file and not field.is_required():
            found.append((*loc, key))
    return found


def _path(data: Any, loc: tuple[Any, ...]) -> str:
    """``loc`` written as in the file: ``a.b[2].c``."""
    path, node = "", data
    for key in loc:
        if isinstance(node, list) and isinstance(key, int):
            path += f"[{key}]"
            node = node[key] if key < len(node) else None
        else:
            path += f".{key}" if path else str(key)
            node = node.get(key) if isinstance(node, dict) else None
    return path


_KINDS = {
    "float_type": "a number", "int_type": "an integer", "bool_type": "true or false", "string_type": "a string",
    "finite_number": "a finite number", "dict_type": "a mapping", "model_type": "a mapping",
    "model_attributes_type": "a mapping", "list_type": "a list", "tuple_type": "a list",
}
_BOUNDS = {"greater_than": "gt", "greater_than_equal": "ge", "less_than": "lt", "less_than_equal": "le"}
_SIGNS = {"gt": ">", "ge": ">=", "lt": "<", "le": "<="}


def _message(entry: Any, schema: Any, by_name: bool) -> str:
    """Describe what is wrong and what is asked, in the words of the files (not pydantic's)."""
    kind, ctx, loc = entry["type"], entry.get("ctx") or {}, tuple(entry["loc"])
    got = f", got {_short(entry.get('input'))}"
    if kind == "missing":
        return "missing entry (the list is too short)" if isinstance(loc[-1], int) else "missing key"
    if kind == "extra_forbidden":
        return f"unknown key '{loc[-1]}' (known: {', '.join(_known(schema, loc[:-1], by_name))})"
    if kind in _KINDS:
        return f"must be {_KINDS[kind]}{got}"
    if kind in _BOUNDS:
        return f"must be {_interval(schema, loc, ctx)}{got}"
    if kind == "literal_error":
        return f"must be one of {ctx['expected']}{got}"
    if kind in ("too_short", "too_long"):
        size = ctx.get("min_length") if kind == "too_short" else ctx.get("max_length")
        bound = "at least" if kind == "too_short" else "at most"
        return f"must have {bound} {size} {'entry' if size == 1 else 'entries'}, got {ctx['actual_length']}"
    if kind in ("value_error", "assertion_error"):
        return str(ctx.get("error", entry["msg"]))
    return f"{entry['msg'][0].lower()}{entry['msg'][1:]}{got}"


def _interval(schema: Any, loc: tuple[Any, ...], ctx: dict[str, Any]) -> str:
    """``in [0, 60]`` from both bounds of the field at ``loc``, or ``> 0`` from the one bound broken."""
    target, field = _walk(schema, loc) if schema is not None else (None, None)
    items = list(field.metadata) if field is not None else []
    if typing.get_origin(target) is Annotated:  # an entry of a list or mapping
        for extra in typing.get_args(target)[1:]:
            items += getattr(extra, "metadata", [extra])
    bounds = {kind: getattr(item, kind) for item in items for kind in _SIGNS if hasattr(item, kind)}
    low = next((kind for kind in ("gt", "ge") if kind in bounds), None)
    high = next((kind for kind in ("lt", "le") if kind in bounds), None)
    if low and high:
        return (f"in {'(' if low == 'gt' else '['}{bounds[low]:g}, {bounds[high]:g}{')' if high == 'lt' else ']'}")
    kind, value = next(iter(ctx.items()))
    return f"{_SIGNS[kind]} {value:g}"


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _walk(schema: Any, loc: tuple[Any, ...]) -> tuple[Any, Any]:
    """Return the annotation at ``loc`` inside ``schema`` and the field info when its last key names a model field."""
    target, field = schema, None
    for key in loc:
        target, field = _unwrap(target), None
        if isinstance(target, type) and issubclass(target, BaseModel):
            field = next((f for n, f in target.model_fields.items() if key in (n, f.alias)), None)
            target = None if field is None else field.annotation
        elif typing.get_origin(target) in (list, dict):
            target = typing.get_args(target)[-1]
        elif typing.get_origin(target) is tuple and isinstance(key, int) and key < len(typing.get_args(target)):
            target = typing.get_args(target)[key]
        else:
            return None, None
    return target, field


def _known(schema: Any, loc: tuple[Any, ...], by_name: bool) -> list[str]:
    """Return the keys of the model at ``loc`` inside ``schema`` (empty if there is none)."""
    target = _unwrap(_walk(schema, loc)[0])
    if not (isinstance(target, type) and issubclass(target, BaseModel)):
        return []
    return [name if by_name else field.alias or name for name, field in target.model_fields.items()]


def _unwrap(annotation: Any) -> Any:
    """``X`` of ``Annotated[X, ...]`` and of ``X | None``."""
    while True:
        origin = typing.get_origin(annotation)
        if origin is Annotated:
            annotation = typing.get_args(annotation)[0]
        elif origin in (typing.Union, types.UnionType):
            members = [a for a in typing.get_args(annotation) if a is not type(None)]
            if len(members) != 1:
                return annotation
            annotation = members[0]
        else:
            return annotation


def shipped_config(package: str, filename: str, folder: str = "config") -> Path:
    """Path of ``<folder>/<filename>`` of a workspace package.

    The source tree comes first (``src/<pkg>/<folder>``, what an editable pip install runs from); a colcon install
    has it in the package's ament share directory instead.
    """
    spec = importlib.util.find_spec(package)
    if spec is not None and spec.origin is not None:
        source = Path(spec.origin).resolve().parent.parent / folder / filename
        if source.is_file():
            return source
    from ament_index_python.packages import get_package_share_directory

    return Path(get_package_share_directory(package)) / folder / filename
