"""Checks on a raw JSON document that the models cannot make: nesting depth, strings
UTF-8 cannot encode, NUL characters, integers beyond 64 bits, and repeated keys.

Python's ``json`` module accepts all three: it recurses until the interpreter's limit,
decodes ``"\\ud800"`` (and the raw bytes of a surrogate) to a lone surrogate that no
database, CSV writer or JSON response can encode later, and reads ``1e400``-sized
integers that no float, SQL integer or numpy array holds. It also reads ``"\\u0000"``
(NUL), which PostgreSQL cannot store in text and which makes a CSV file binary, and an
object that repeats a key, of which it keeps the last (``{"role": "read", "role":
"admin"}`` is an admin). The service runs
`json_body_errors` on every JSON body before any route sees it; an ingest fast path
or a producer can call the same function (or `unencodable`) on its own.
"""

from __future__ import annotations

import json
import math
import re
from typing import Any

#: The deepest nesting of arrays and objects a JSON body may have (the top level is 1).
MAX_JSON_DEPTH = 64
#: Integers in a JSON body must fit a signed 64-bit integer.
MIN_JSON_INT, MAX_JSON_INT = -(2**63), 2**63 - 1

#: A surrogate code point: a str holding one cannot be encoded as UTF-8.
_SURROGATE = re.compile("[\ud800-\udfff]")
#: What may decode to a lone surrogate: a \\uD800-\\uDFFF escape, or (json.loads reads
#: bytes with 'surrogatepass') the 3-byte form of a surrogate.
_RAW_SURROGATE = re.compile(rb"\\u[dD][89a-fA-F]|\xed[\xa0-\xbf]")
_TEXT_SURROGATE = re.compile(r"\\u[dD][89a-fA-F]|[\ud800-\udfff]")
#: NUL as JSON writes it (a raw control character is invalid JSON, which the parser refuses)
_RAW_NUL = b"\\u0000"
_TEXT_NUL = "\\u0000"
#: For bytes.translate: braces become brackets (depth does not care which), and every
#: byte but those and the quote is deleted.
_BRACES_AS_BRACKETS = bytes.maketrans(b"{}", b"[]")
_NOT_STRUCTURE = bytes(b for b in range(256) if b not in b'[]{}"')
_DIGITS_TO_ZERO = bytes.maketrans(b"123456789", b"000000000")
#: 19 digits in a row: an integer literal that may lie outside 64 bits. The range's ends
#: have 19 digits themselves (2**63 = 9223372036854775808 is just outside), so such a
#: document is parsed and its integers compared with the range.
_LONG_DIGITS = b"0" * 19


def unencodable(text: str) -> bool:
    """Whether ``text`` holds a lone surrogate, which UTF-8 (and so every store,
    CSV file and JSON response of the service) cannot encode."""
    return not text.isascii() and _SURROGATE.search(text) is not None


def _brackets(raw: bytes) -> bytes:
    """The brackets and braces of ``raw`` that lie outside strings, in order, braces
    written as brackets."""
    # drop escaped backslashes first, so that what remains of a \" is an escaped quote
    if b"\\" in raw:
        raw = raw.replace(b"\\\\", b"").replace(b'\\"', b"")
    kept = raw.translate(_BRACES_AS_BRACKETS, _NOT_STRUCTURE)
    if b'"' not in kept:
        return kept
    # A string without brackets is left as "": dropping those pairs leaves no quote
    # unless some string holds a bracket (a run of quotes before the first such string
    # has odd length), which is rare; only then split on the quotes (they alternate
    # open/close, so the even pieces lie outside strings).
    fast = kept.replace(b'""', b"")
    if b'"' not in fast:
        return fast
    return b"".join(kept.split(b'"')[::2])


def json_depth(raw: bytes | str, limit: int = MAX_JSON_DEPTH) -> int | None:
    """The nesting depth of the arrays and objects of a JSON text (the top level is 1),
    ``limit + 1`` once it is over ``limit`` (it does not count further), or None when
    its brackets do not balance (it is not JSON; a ``[`` closed by ``}`` is left to the
    parser). A few passes in C over ``raw``."""
    data = raw.encode("utf-8", "surrogatepass") if isinstance(raw, str) else raw
    brackets = _brackets(data)
    # peel the innermost pairs, one level per pass: a balanced sequence of depth d is
    # empty after d passes, one that does not match stops shrinking
    for depth in range(limit + 1):
        if not brackets:
            return depth
        peeled = brackets.replace(b"[]", b"")
        if len(peeled) == len(brackets):
            return None
        brackets = peeled
    return limit + 1


def _suspicious(raw: bytes | str) -> bool:
    """Cheap pre-check: could the document hold a lone surrogate or a long integer?"""
    if isinstance(raw, str):
        if _TEXT_SURROGATE.search(raw) or _TEXT_NUL in raw or "\x00" in raw:
            return True
        raw = raw.encode("utf-8", "surrogatepass")
    elif b"\\" in raw and b"\\u" in raw and _RAW_NUL in raw:
        return True
    elif (b"\\" in raw and b"\\u" in raw or b"\xed" in raw) and _RAW_SURROGATE.search(raw):
        return True
    return may_hold_long_integer(raw)


#: What a string holding NUL is told (a value or an object key).
NUL_MESSAGE = (
    "holds a NUL character (U+0000), which the gate does not store (PostgreSQL cannot keep "
    "it in text, and it makes a CSV export binary); remove it"
)


class _Repeated(dict[str, Any]):
    """A parsed JSON object that repeated keys (``repeated``: each such key once)."""

    repeated: list[str]


def _pairs(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    """``object_pairs_hook`` for ``json.loads``: a dict, marked when a key repeats."""
    found = dict(pairs)
    if len(found) == len(pairs):
        return found
    marked = _Repeated(found)
    seen: set[str] = set()
    repeated: list[str] = []
    for key, _ in pairs:
        if key in seen and key not in repeated:
            repeated.append(key)
        seen.add(key)
    marked.repeated = repeated
    return marked


def may_hold_long_integer(raw: bytes) -> bool:
    """Whether ``raw`` holds 19 digits in a row: an integer literal there may lie outside
    the signed 64-bit range (one pass in C)."""
    return _LONG_DIGITS in raw.translate(_DIGITS_TO_ZERO)


def _error(loc: tuple[str | int, ...], kind: str, msg: str) -> dict[str, Any]:
    return {"loc": list(loc), "msg": msg, "type": kind}


def json_value_errors(value: Any, loc: tuple[str | int, ...] = ()) -> list[dict[str, Any]]:
    """Located errors for every string (or object key) of a parsed JSON value that holds a
    lone surrogate or NUL, every integer outside the signed 64-bit range, and every key
    an object repeats (when parsed with `_pairs`).

    ``value`` is what ``json.loads`` returns; errors are ``{"loc", "msg", "type"}`` as
    pydantic writes them, located below ``loc``.
    """
    errors: list[dict[str, Any]] = []
    pending: list[tuple[tuple[str | int, ...], Any]] = [(loc, value)]
    while pending:
        where, node = pending.pop()
        if type(node) is str:
            if "\x00" in node:
                errors.append(_error(where, "string_nul", NUL_MESSAGE))
            if unencodable(node):
                errors.append(
                    _error(
                        where,
                        "string_unencodable",
                        "holds a lone surrogate (U+D800 to U+DFFF), which UTF-8 cannot "
                        "encode; send the character itself or a valid surrogate pair",
                    )
                )
        elif type(node) is int:
            if not MIN_JSON_INT <= node <= MAX_JSON_INT:
                errors.append(
                    _error(
                        where,
                        "int_too_large",
                        f"an integer of {len(str(abs(node)))} digits is outside the signed "
                        "64-bit range [-2**63, 2**63 - 1] that the gate stores and computes "
                        "with; send it as a float or a string",
                    )
                )
        elif isinstance(node, dict):
            for key in getattr(node, "repeated", ()):
                errors.append(
                    _error(
                        (*where, renderable(key)),
                        "json_duplicate_key",
                        f"the key {renderable(key)!r} appears more than once in this object; "
                        "a JSON object here must not repeat a key (which one would count "
                        "is undefined)",
                    )
                )
            for key, item in node.items():
                if "\x00" in key:
                    errors.append(
                        _error(
                            (*where, key.replace("\x00", "\\u0000")),
                            "string_nul",
                            "the key " + NUL_MESSAGE,
                        )
                    )
                if unencodable(key):
                    errors.append(
                        _error(
                            (*where, key.encode("utf-8", "backslashreplace").decode()),
                            "string_unencodable",
                            "the key holds a lone surrogate (U+D800 to U+DFFF), which "
                            "UTF-8 cannot encode",
                        )
                    )
                pending.append(((*where, key), item))
        elif type(node) is list:
            pending.extend(((*where, i), item) for i, item in enumerate(node))
    errors.sort(key=lambda e: [str(part) for part in e["loc"]])
    return errors


def json_body_errors(
    raw: bytes | str, *, max_depth: int = MAX_JSON_DEPTH, loc: tuple[str | int, ...] = ("body",)
) -> list[dict[str, Any]]:
    """The errors of a raw JSON document that a model cannot see (see the module's doc),
    located below ``loc``: bytes that are not UTF-8, brackets that do not balance, and the
    five above. [] for a document without them, or one that does not parse for another
    reason (the parser's own error reports that).

    A few passes over the bytes in C, then one parse (``json.loads`` with a hook that
    notes repeated keys); the parsed value is walked only when the bytes may hold a lone
    surrogate, NUL or an integer of 19 digits or more, or a key repeats.
    """
    if isinstance(raw, bytes) and not raw.isascii():
        try:
            raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            return [
                _error(
                    loc,
                    "json_invalid",
                    f"the body is not UTF-8 (byte {exc.start}: {exc.reason}); JSON is sent "
                    "as UTF-8",
                )
            ]
    depth = json_depth(raw, max_depth)
    if depth is None:
        return [_error(loc, "json_invalid", "not valid JSON: its brackets do not balance")]
    if depth > max_depth:
        return [
            _error(
                loc,
                "json_too_deep",
                f"JSON nested deeper than {max_depth} levels of arrays and objects, the "
                "limit of every request body",
            )
        ]
    repeated = False

    def pairs(items: list[tuple[str, Any]]) -> dict[str, Any]:
        nonlocal repeated
        found = _pairs(items)
        repeated = repeated or type(found) is _Repeated
        return found

    try:
        value = json.loads(raw, object_pairs_hook=pairs)
    except (ValueError, RecursionError):
        return []
    if not repeated and not _suspicious(raw):
        return []
    return json_value_errors(value, loc)


def renderable(value: Any) -> Any:
    """``value`` made renderable as strict JSON: NaN and the infinities become the strings
    "NaN", "Infinity" and "-Infinity", and strings and keys that UTF-8 cannot encode are
    written with backslash escapes. For echoing invalid input back in an error."""
    if isinstance(value, float) and not math.isfinite(value):
        return "NaN" if math.isnan(value) else ("Infinity" if value > 0 else "-Infinity")
    if isinstance(value, str):
        return value.encode("utf-8", "backslashreplace").decode() if unencodable(value) else value
    if isinstance(value, dict):
        return {renderable(k): renderable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [renderable(v) for v in value]
    return value
