"""A strict JSON reader: what Python's ``json`` module accepts but strict JSON does not.

Python's parser takes a repeated key (the last one wins), ``NaN`` and
``Infinity`` literals, and numbers that overflow a double.  A scenario file
must be strict JSON, so :func:`read_scenario_document` parses it with hooks
that keep those cases as markers and refuses the first one with a
:class:`~fmu_ctrl.exceptions.ScenarioError` naming its JSON path
(:func:`json_path`: ``a.b[2].c``).
"""

import hashlib
import json
import math
import sys
from pathlib import Path
from typing import Any, BinaryIO

from fmu_ctrl.exceptions import ScenarioError
from fmu_ctrl.files import FileRefused, read_regular_file

#: Largest scenario file read, bytes.
MAX_SCENARIO_BYTES = 16 << 20
#: How messages name a scenario read from standard input (``-`` on the command line).
STDIN_SOURCE = "<stdin>"


def read_scenario_document(path: Path) -> dict[str, Any]:
    """Parse a scenario file strictly: UTF-8, no duplicate keys, no NaN or Infinity.

    Parameters
    ----------
    path : Path
        The JSON file.

    Returns
    -------
    dict
        The parsed document.

    Raises
    ------
    ScenarioError
        If the file cannot be read or is not strict JSON.
    """
    source = str(path)
    try:  # a regular file only (a FIFO never blocks, /dev/zero never ends), bounded
        raw = read_regular_file(path, MAX_SCENARIO_BYTES)
    except FileRefused as exc:
        raise ScenarioError(source, "", exc.reason) from None
    return document_from_bytes(raw, source)


def read_stdin_document(stream: BinaryIO | None = None) -> dict[str, Any]:
    """Parse a scenario given on standard input (``fmu-ctrl simulate -``) as strictly as a file.

    Parameters
    ----------
    stream : binary file, optional
        Where to read; ``sys.stdin.buffer`` by default.

    Returns
    -------
    dict
        The parsed document; messages name it :data:`STDIN_SOURCE`.
    """
    stream = sys.stdin.buffer if stream is None else stream
    try:
        raw = stream.read(MAX_SCENARIO_BYTES + 1)
    except OSError as exc:
        raise ScenarioError(STDIN_SOURCE, "", f"cannot read: {exc.strerror}") from None
    return document_from_bytes(raw, STDIN_SOURCE)


def document_from_bytes(raw: bytes, source: str) -> dict[str, Any]:
    """Decode and parse a scenario's bytes (at most ``MAX_SCENARIO_BYTES + 1`` read)."""
    if len(raw) > MAX_SCENARIO_BYTES:
        raise ScenarioError(source, "", f"larger than {MAX_SCENARIO_BYTES >> 20} MiB")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError(source, "", f"not UTF-8 (byte {exc.start})") from None
    document = parse_json_text(text, source)
    if not isinstance(document, dict):
        raise ScenarioError(source, "", "the top level must be a JSON object")
    return document


def parse_json_text(text: str, source: str) -> Any:
    """Parse JSON text strictly (no duplicate keys, NaN, Infinity or overflowing numbers).

    Parameters
    ----------
    text : str
        The JSON text: a file's, standard input's or a ``--set`` value.
    source : str
        Where it came from, for messages.

    Returns
    -------
    Any
        The parsed value.

    Raises
    ------
    ScenarioError
        Naming `source` and, for a value strict JSON refuses, its JSON path.
    """
    try:
        document = json.loads(
            text,
            object_pairs_hook=JsonObject.from_pairs,
            parse_constant=NonFiniteLiteral,
            parse_int=int_or_infinity,
        )
    except json.JSONDecodeError as exc:
        raise ScenarioError(
            source, "", f"not valid JSON: {exc.msg} at line {exc.lineno} column {exc.colno}"
        ) from None
    except RecursionError:
        raise ScenarioError(source, "", "not valid JSON: nested too deeply") from None
    try:
        refuse_non_strict(document, source, "")
    except RecursionError:
        raise ScenarioError(source, "", "not valid JSON: nested too deeply") from None
    return document


def int_or_infinity(text: str) -> int | float:
    """Parse a JSON integer; one too large for a double becomes ``inf`` (refused later).

    Python's ``int`` would accept it and only fail, with a traceback, where the
    value is converted to float (or refuse more than 4300 digits outright).
    """
    digits = text.lstrip("-")
    if len(digits) > 308:  # 1e308 is about the largest double
        return math.inf
    value = int(text)
    return value if math.isfinite(float(value)) else math.inf


class NonFiniteLiteral(str):
    """A ``NaN``, ``Infinity`` or ``-Infinity`` the JSON parser met, kept to be refused.

    The parser's hooks do not know where in the document they are, so the
    offending values are parsed into markers and refused by
    :func:`refuse_non_strict`, which does know the JSON path.
    """


class JsonObject(dict):
    """A parsed JSON object that remembers the first key it saw twice, if any."""

    duplicate: str | None = None

    @classmethod
    def from_pairs(cls, pairs: list[tuple[str, Any]]) -> "JsonObject":
        """Build the object from the parser's key-value pairs, noting a repeated key."""
        obj = cls()
        for key, value in pairs:
            if key in obj and obj.duplicate is None:
                obj.duplicate = key
            obj[key] = value
        return obj


def refuse_non_strict(node: Any, source: str, where: str) -> None:
    """Refuse what strict JSON forbids but Python's parser accepts, naming the field.

    That is a repeated key, a ``NaN``/``Infinity`` literal, and a number that
    overflows a double (``1e999``, which the parser turns into inf).

    Parameters
    ----------
    node : Any
        Parsed JSON value.
    source : str
        File name for messages.
    where : str
        JSON path of `node`.

    Raises
    ------
    ScenarioError
        Naming the field of the first such value.
    """
    if isinstance(node, NonFiniteLiteral):
        raise ScenarioError(source, where, f"{node} is not a JSON number")
    if isinstance(node, float) and not math.isfinite(node):
        raise ScenarioError(source, where, "number is out of the range of a double")
    if isinstance(node, JsonObject) and node.duplicate is not None:
        key = node.duplicate
        raise ScenarioError(source, f"{where}.{key}" if where else key, "duplicate key")
    if isinstance(node, dict):
        for key, value in node.items():
            refuse_non_strict(value, source, f"{where}.{key}" if where else key)
    elif isinstance(node, list):
        for index, value in enumerate(node):
            refuse_non_strict(value, source, f"{where}[{index}]")


def json_path(parts: Any) -> str:
    """Return a deque of JSON path parts as ``a.b[2].c``."""
    text = ""
    for part in parts:
        text += f"[{part}]" if isinstance(part, int) else (f".{part}" if text else str(part))
    return text


def canonical_sha256(document: Any) -> str:
    """Return the sha256 of a JSON document's canonical text (keys sorted, no spaces, ASCII).

    The one content hash of a JSON document: a scenario's ``content_hash`` and the
    inputs of a design review without a scenario.
    """
    canonical = json.dumps(document, sort_keys=True, separators=(",", ":"), ensure_ascii=True)
    return hashlib.sha256(canonical.encode("ascii")).hexdigest()
