"""Decode CDR messages (XCDR1, as ROS 2 records them) from the ``ros2msg`` schema a bag carries with them.

An MCAP ``ros2msg`` schema is the ``.msg`` text of the type, then, for each nested type, a line of ``=`` and
``MSG: pkg/Type`` and that type's text. `CdrDecoder` compiles such a text once into a decoder that turns
the raw bytes of one message into plain Python: a struct is a ``dict`` of field name to value, a string a
``str``, a bool a ``bool``, an array of structs or strings a ``list``, and an array of numbers a read-only
``numpy`` array over the message's bytes (no copy); a ``byte`` is a 1-byte ``bytes``, as rclpy gives it.
Nothing of ROS is imported: a bag reads where ROS is not installed, and the same bytes decode to the
values rclpy's deserializer gives.

CDR in short (OMG DDS-XTypes 1.3, section 7.4.3, "XCDR1"): a 4-byte encapsulation header (``00 01``:
little-endian, ``00 00``: big-endian, then 2 option bytes), then the fields in order, each primitive
aligned to its own size (8 at most) counted from the end of the header; a string is a ``uint32`` length
that counts its terminating NUL, then the bytes; a sequence (``T[]``, ``T[<=N]``) is a ``uint32`` count,
then the elements; a fixed array (``T[N]``) is the elements alone.
"""

from __future__ import annotations

import re
import struct
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

__all__ = ["CdrDecoder", "CdrError", "CdrPadding", "parse_schema"]

_HEADER = 4
_SECTION = re.compile(r"^=+\s*$", re.MULTILINE)

# ros2msg primitive -> (struct format, numpy dtype char, size). A byte is a 1-byte ``bytes`` as in rclpy, char
# a uint8 (ROS 2); arrays of either are uint8 arrays.
_PRIMITIVES: dict[str, tuple[str, str, int]] = {
    "bool": ("?", "?", 1), "byte": ("c", "u1", 1), "char": ("B", "u1", 1),
    "int8": ("b", "i1", 1), "uint8": ("B", "u1", 1), "int16": ("h", "i2", 2), "uint16": ("H", "u2", 2),
    "int32": ("i", "i4", 4), "uint32": ("I", "u4", 4), "int64": ("q", "i8", 8), "uint64": ("Q", "u8", 8),
    "float32": ("f", "f4", 4), "float64": ("d", "f8", 8),
}
_STRINGS = frozenset({"string", "wstring"})
# Types every ROS 2 installation defines, which a schema may name without a section of their own.
_BUILTIN_TEXT = {
    "builtin_interfaces/Time": "int32 sec\nuint32 nanosec\n",
    "builtin_interfaces/Duration": "int32 sec\nuint32 nanosec\n",
}


class CdrError(ValueError):
    """A schema that does not parse, or bytes that do not decode as the type."""


@dataclass(frozen=True)
class _Field:
    """One field of a struct: its name, element type (``pkg/Type`` for a struct), and array kind."""

    name: str
    type: str
    array: str  # "" (a single value), "seq" (T[] or T[<=N]) or "fixed" (T[N])
    length: int = 0  # of a fixed array


def _qualify(type_name: str, package: str) -> str:
    """``pkg/msg/Type`` or ``pkg/Type`` as ``pkg/Type``; a bare ``Type`` in ``package`` (``Header``:
    std_msgs)."""
    parts = type_name.split("/")
    if len(parts) == 3:
        return f"{parts[0]}/{parts[2]}"
    if len(parts) == 2:
        return type_name
    if type_name == "Header":
        return "std_msgs/Header"
    return f"{package}/{type_name}"


def _parse_fields(text: str, package: str) -> list[_Field]:
    fields = []
    for line in text.splitlines():
        code = line.split("#", 1)[0].strip()
        if not code:
            continue
        tokens = code.split(None, 2)
        if len(tokens) < 2:
            raise CdrError(f"cannot parse the schema line {line.strip()!r}")
        type_text, name = tokens
        if "=" in name or (len(tokens) > 2 and tokens[2].startswith("=")):
            continue  # a constant: not on the wire
        array, length = "", 0
        if type_text.endswith("]"):
            type_text, bound = type_text[:-1].split("[", 1)
            if bound == "" or bound.startswith("<="):
                array = "seq"
            else:
                array, length = "fixed", int(bound)
        base = type_text.split("<=", 1)[0]  # string<=N: a bounded string is a string on the wire
        if base not in _PRIMITIVES and base not in _STRINGS:
            base = _qualify(base, package)
        fields.append(_Field(name.split("=", 1)[0], base, array, length))
    return fields


def parse_schema(type_name: str, text: str) -> dict[str, list[_Field]]:
    """The structs of a ``ros2msg`` schema: ``pkg/Type`` -> fields, the top-level type under ``type_name``
    (``pkg/msg/Type`` or ``pkg/Type``), builtin_interfaces/Time and Duration always included.

    >>> sorted(parse_schema("p/msg/A", "int32 x\\nbuiltin_interfaces/Time t"))
    ['builtin_interfaces/Duration', 'builtin_interfaces/Time', 'p/A']
    """
    top = _qualify(type_name, "")
    sections = _SECTION.split(text)
    structs = {name: _parse_fields(t, name.split("/")[0]) for name, t in _BUILTIN_TEXT.items()}
    structs[top] = _parse_fields(sections[0], top.split("/")[0])
    for section in sections[1:]:
        section = section.strip("\n")
        if not section.strip():
            continue
        head, _, body = section.partition("\n")
        if not head.startswith("MSG: "):
            raise CdrError(f"a schema section of {type_name} without its 'MSG: pkg/Type' line")
        name = _qualify(head[5:].strip(), "")
        structs[name] = _parse_fields(body, name.split("/")[0])
    return structs


# A compiled reader: (buffer, position) -> (value, next position).
_Read = Callable[[bytes, int], tuple[Any, int]]


class CdrDecoder:
    """Decode the CDR bytes of one message type, compiled from the bag's schema.

    Parameters
    ----------
    type_name : str
        ``pkg/msg/Type`` (the MCAP schema name).
    schema_text : str
        The ``ros2msg`` schema (the MCAP schema record's data).

    Raises
    ------
    CdrError
        The schema does not parse or names a type it does not define.

    Examples
    --------
    >>> d = CdrDecoder("builtin_interfaces/msg/Time", "int32 sec\\nuint32 nanosec")
    >>> d.decode(bytes([0, 1, 0, 0, 7, 0, 0, 0, 9, 0, 0, 0]))
    {'sec': 7, 'nanosec': 9}
    """

    def __init__(self, type_name: str, schema_text: str) -> None:
        self.type_name = type_name
        self._structs = parse_schema(type_name, schema_text)
        top = _qualify(type_name, "")
        self._readers = {order: self._struct_reader(top, order, set()) for order in "<>"}

    def decode(self, data: bytes | bytearray | memoryview) -> dict[str, Any]:
        """The message's fields (module docstring for the Python types).

        Raises
        ------
        CdrError
            Bytes that are too short, or an encapsulation other than plain CDR.
        """
        data = bytes(data)
        if len(data) < _HEADER or data[0] != 0 or data[1] > 1:
            raise CdrError(f"not a plain CDR message (encapsulation {data[:2].hex() or 'missing'})")
        try:
            value, _ = self._readers["<" if data[1] == 1 else ">"](data, _HEADER)
        except (struct.error, ValueError, IndexError, UnicodeDecodeError) as e:
            raise CdrError(f"{self.type_name}: {' '.join(str(e).split()) or type(e).__name__}") from None
        return value

    # -- compilation: one closure per field, built once per type and byte order -----------------------------

    def _struct_reader(self, name: str, order: str, stack: set[str]) -> _Read:
        fields = self._structs.get(name)
        if fields is None:
            raise CdrError(f"the schema of {self.type_name} does not define {name}")
        if name in stack:
            raise CdrError(f"the schema of {self.type_name} defines {name} in terms of itself")
        if not fields:  # an empty struct goes out as one uint8 (rosidl's structure_needs_at_least_one_member)
            fields = [_Field("structure_needs_at_least_one_member", "uint8", "")]
        readers = [(f.name, self._field_reader(f, order, stack | {name})) for f in fields]

        def read(buf: bytes, pos: int) -> tuple[dict[str, Any], int]:
            out = {}
            for field_name, reader in readers:
                out[field_name], pos = reader(buf, pos)
            return out, pos

        return read

    def _field_reader(self, f: _Field, order: str, stack: set[str]) -> _Read:
        count = struct.Struct(order + "I")
        if f.array == "":
            return self._element_reader(f.type, order, stack)

        def element_count(buf: bytes, pos: int) -> tuple[int, int]:
            """A sequence's 4-aligned uint32 length, or an array's fixed one; and the position after it."""
            if f.array != "seq":
                return f.length, pos
            pos += -(pos - _HEADER) % 4
            (n,) = count.unpack_from(buf, pos)
            return n, pos + 4

        if f.type in _PRIMITIVES:
            _, dtype_char, size = _PRIMITIVES[f.type]
            dtype = np.dtype(dtype_char if size == 1 else order + dtype_char)

            def read_array(buf: bytes, pos: int) -> tuple[np.ndarray, int]:
                n, pos = element_count(buf, pos)
                if n:
                    pos += -(pos - _HEADER) % size
                end = pos + n * size
                if end > len(buf):
                    raise CdrError(f"{f.name}: {n} elements run past the end of the message")
                arr = np.frombuffer(buf, dtype=dtype, count=n, offset=pos)  # read-only: bytes are
                return arr, end

            return read_array
        element = self._element_reader(f.type, order, stack)

        def read_list(buf: bytes, pos: int) -> tuple[list[Any], int]:
            n, pos = element_count(buf, pos)
            if n > len(buf):
                raise CdrError(f"{f.name}: {n} elements run past the end of the message")
            out = []
            for _ in range(n):
                value, pos = element(buf, pos)
                out.append(value)
            return out, pos

        return read_list

    def _element_reader(self, type_name: str, order: str, stack: set[str]) -> _Read:
        if type_name in _STRINGS:
            length = struct.Struct(order + "I")
            wide = type_name == "wstring"

            def read_string(buf: bytes, pos: int) -> tuple[str, int]:
                pos += -(pos - _HEADER) % 4
                (n,) = length.unpack_from(buf, pos)
                pos += 4
                if wide:  # n characters of 4 bytes (Fast DDS), no terminator
                    end = pos + 4 * n
                    text = buf[pos:end].decode("utf-32-le" if order == "<" else "utf-32-be")
                else:
                    end = pos + n
                    text = buf[pos:end - 1].decode("utf-8") if n else ""
                if end > len(buf):
                    raise CdrError(f"a string of {n} bytes runs past the end of the message")
                return text, end

            return read_string
        if type_name in _PRIMITIVES:
            fmt, _, size = _PRIMITIVES[type_name]
            s = struct.Struct(order + fmt)
            unpack_from = s.unpack_from

            def read_primitive(buf: bytes, pos: int) -> tuple[Any, int]:
                pos += -(pos - _HEADER) % size
                return unpack_from(buf, pos)[0], pos + size

            return read_primitive
        return self._struct_reader(type_name, order, stack)


class CdrPadding:
    """Set the alignment bytes of a message's CDR to zero, the same walk of the schema as `CdrDecoder`.

    A serializer leaves the bytes it skips to align a field as it found them in its buffer (rclpy's
    ``serialize_message`` does), so the same message can serialize to different bytes from one call, or one
    process, to the next. With its padding zeroed it is the same bytes wherever it was made (a dataset's bag
    from a local worker or a Dask worker); the values are untouched.

    The walk remembers the layout it found: where each string and sequence length was and what it said, and
    which bytes were padding. Where the lengths repeat (a rig's messages keep their names and sizes), the
    next message of the same size has the same layout, which checking those lengths in order proves: every
    field's position follows from the lengths before it. Then only the padding is zeroed, with no walk.

    Parameters
    ----------
    type_name, schema_text : str
        As for `CdrDecoder`.
    """

    def __init__(self, type_name: str, schema_text: str) -> None:
        self.type_name = type_name
        self._structs = parse_schema(type_name, schema_text)
        self._top = _qualify(type_name, "")
        self._layout: _Layout | None = None

    def __call__(self, data: bytes | bytearray) -> bytes:
        buf = bytearray(data)
        if len(buf) < _HEADER or buf[0] != 0 or buf[1] > 1:
            raise CdrError(f"not a plain CDR message (encapsulation {bytes(buf[:2]).hex() or 'missing'})")
        count = struct.Struct(("<" if buf[1] == 1 else ">") + "I")
        layout = self._layout
        if layout is not None and layout.fits(buf, count):
            for lo, hi in layout.padding:
                buf[lo:hi] = bytes(hi - lo)
            buf[layout.end:] = bytes(len(buf) - layout.end)
            return bytes(buf)
        lengths: list[tuple[int, int]] = []
        zeroed: list[tuple[int, int]] = []

        def length_at(pos: int) -> int:
            (n,) = count.unpack_from(buf, pos)
            lengths.append((pos, n))
            return n

        def align(pos: int, size: int) -> int:
            n = -(pos - _HEADER) % size
            if n:
                if pos + n > len(buf):  # a slice past the end would lengthen the buffer
                    raise CdrError(f"{self.type_name}: the message ends {pos + n - len(buf)} bytes early")
                buf[pos:pos + n] = bytes(n)
                zeroed.append((pos, pos + n))
            return pos + n

        def element(type_name: str, pos: int) -> int:
            if type_name in _STRINGS:
                pos = align(pos, 4)
                n = length_at(pos)
                return pos + 4 + (4 * n if type_name == "wstring" else n)
            if type_name in _PRIMITIVES:
                size = _PRIMITIVES[type_name][2]
                return align(pos, size) + size
            return struct_(type_name, pos)

        def struct_(name: str, pos: int) -> int:
            fields = self._structs.get(name)
            if fields is None:
                raise CdrError(f"the schema of {self.type_name} does not define {name}")
            for f in fields or [_Field("structure_needs_at_least_one_member", "uint8", "")]:
                if f.array == "":
                    pos = element(f.type, pos)
                    continue
                if f.array == "seq":
                    pos = align(pos, 4)
                    n = length_at(pos)
                    pos += 4
                else:
                    n = f.length
                if f.type in _PRIMITIVES:
                    size = _PRIMITIVES[f.type][2]
                    pos = (align(pos, size) if n else pos) + n * size
                else:
                    if n > len(buf) - pos:  # each element takes a byte at least: a corrupt length
                        raise CdrError(f"{self.type_name}: a sequence of {n} {f.type} in "
                                       f"{len(buf) - pos} bytes")
                    for _ in range(n):
                        pos = element(f.type, pos)
            return pos

        try:
            end = struct_(self._top, _HEADER)
        except struct.error as e:
            raise CdrError(f"{self.type_name}: {' '.join(str(e).split())}") from None
        if end > len(buf):
            raise CdrError(f"{self.type_name}: the message ends {end - len(buf)} bytes early")
        buf[end:] = bytes(len(buf) - end)  # the serializer's padding of the whole message to 4 bytes
        self._layout = _Layout(len(buf), buf[1], lengths, zeroed, end)
        return bytes(buf)


class _Layout(NamedTuple):
    """What a `CdrPadding` walk found in one message."""

    size: int
    order: int  # the encapsulation byte: 1 little-endian, 0 big-endian
    lengths: list[tuple[int, int]]  # (position, value) of each string and sequence length, in walk order
    padding: list[tuple[int, int]]  # (start, end) of each run of alignment bytes
    end: int  # where the data end (the rest is the serializer's tail)

    def fits(self, buf: bytearray, count: struct.Struct) -> bool:
        """Whether ``buf`` has this layout: the same size and byte order, and at each length position the
        same length (the first is where it was, since nothing variable precedes it; then by induction each
        next one)."""
        if len(buf) != self.size or buf[1] != self.order:
            return False
        unpack_from = count.unpack_from
        return all(unpack_from(buf, pos)[0] == n for pos, n in self.lengths)
