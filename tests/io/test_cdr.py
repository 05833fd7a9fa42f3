"""`rotor_rig.bag.cdr` against rclpy: every rig message type, and the standard types the rig records, decode
from rclpy's serialized bytes (and from a big-endian copy) to the values of the message's fields; zeroing
their padding (`CdrPadding`) keeps every value, and only padding changes."""

from __future__ import annotations

import array
import importlib
import math

import numpy as np
import pytest

rclpy_serialization = pytest.importorskip("rclpy.serialization")

from nodes import topics  # noqa: E402
from rotor_rig.bag import message_definition  # noqa: E402
from rotor_rig.bag.cdr import CdrDecoder, CdrError, CdrPadding  # noqa: E402


def _fill(msg, seed: int):
    """Give every field of ``msg`` a value that is not its default (nested types, two array elements)."""
    rng = np.random.default_rng(seed)
    for name, type_text in msg.get_fields_and_field_types().items():
        if type_text == "boolean":
            value = True
        elif type_text in ("double", "float"):
            value = float(np.float32(rng.normal())) if type_text == "float" else float(rng.normal())
        elif type_text == "octet":
            value = bytes([int(rng.integers(0, 256))])
        elif type_text.startswith(("int", "uint", "long")) or type_text == "char":
            value = int(rng.integers(0, 100))
        elif type_text == "string":
            value = f"{name}-é{seed}"
        elif type_text.startswith("sequence<"):
            inner = type_text[len("sequence<"):-1].split(",")[0]
            if inner == "string":
                value = [f"a{seed}", "", "bé"]
            elif inner in ("double", "float"):
                value = array.array("d" if inner == "double" else "f", rng.normal(size=5).tolist())
            elif inner.startswith(("int", "uint")):
                code = {"int32": "i", "uint32": "I", "int64": "q", "uint64": "Q", "int8": "b", "uint8": "B",
                        "int16": "h", "uint16": "H"}[inner]
                value = array.array(code, rng.integers(0, 100, size=4).tolist())
            else:  # a sequence of messages: its element type from the slot's rosidl type
                slot = msg.SLOT_TYPES[list(msg.get_fields_and_field_types()).index(name)].value_type
                module = importlib.import_module(".".join(slot.namespaces))
                value = [_fill(getattr(module, slot.name)(), seed + k + 1) for k in range(2)]
        else:  # a nested message
            value = _fill(type(getattr(msg, name))(), seed + 7)
        setattr(msg, name, value)
    return msg


def _assert_same(decoded, msg, where: str = "") -> None:
    fields = msg.get_fields_and_field_types()
    assert set(decoded) == set(fields), where
    for name in fields:
        got, want = decoded[name], getattr(msg, name)
        here = f"{where}.{name}"
        if hasattr(want, "get_fields_and_field_types"):
            _assert_same(got, want, here)
        elif isinstance(want, (array.array, np.ndarray)):
            assert isinstance(got, np.ndarray) and not got.flags.writeable, here
            np.testing.assert_array_equal(got, np.asarray(want), err_msg=here)
        elif isinstance(want, list) and want and hasattr(want[0], "get_fields_and_field_types"):
            assert len(got) == len(want), here
            for k, (g, w) in enumerate(zip(got, want, strict=True)):
                _assert_same(g, w, f"{here}[{k}]")
        elif isinstance(want, float) and math.isnan(want):
            assert math.isnan(got), here
        else:
            assert got == want and type(got) is type(want), here


TYPES = sorted({t.msgtype for t in topics.RECORDED} | {topics.FEATURES.msgtype, topics.DIAGNOSTICS.msgtype},
               key=lambda c: c.__name__)


def _schema(msg_type) -> tuple[str, str]:
    type_name = next(t.type_name for t in (*topics.RECORDED, topics.FEATURES) if t.msgtype is msg_type)
    return type_name, message_definition(type_name).text


def _samples(msg_type) -> tuple:
    """A default message and two filled with values (every field set)."""
    return msg_type(), _fill(msg_type(), 1), _fill(msg_type(), 2)


@pytest.mark.parametrize("msg_type", TYPES, ids=lambda c: c.__name__)
def test_decodes_as_rclpy(msg_type):
    decoder = CdrDecoder(*_schema(msg_type))
    for seed, msg in enumerate(_samples(msg_type)):
        data = rclpy_serialization.serialize_message(msg)
        _assert_same(decoder.decode(data), msg, msg_type.__name__ + f"#{seed}")


@pytest.mark.parametrize("msg_type", TYPES, ids=lambda c: c.__name__)
def test_zeroed_padding_keeps_every_value(msg_type):
    decoder, padding = CdrDecoder(*_schema(msg_type)), CdrPadding(*_schema(msg_type))
    for seed, msg in enumerate(_samples(msg_type)):
        data = rclpy_serialization.serialize_message(msg)
        clean = padding(data)
        assert len(clean) == len(data) and padding(clean) == clean
        _assert_same(decoder.decode(clean), rclpy_serialization.deserialize_message(clean, msg_type))
        _assert_same(decoder.decode(clean), msg, msg_type.__name__ + f"#{seed}")
        # Only bytes that were padding changed, and each became zero.
        assert all(c == 0 for d, c in zip(data, clean, strict=True) if d != c)


@pytest.mark.parametrize("msg_type", TYPES, ids=lambda c: c.__name__)
def test_a_remembered_layout_zeroes_what_a_walk_zeroes(msg_type):
    """One CdrPadding over many messages (its remembered layout, checked by the lengths) against a fresh one
    per message (a full walk), with other garbage in the padding each time."""
    reused = CdrPadding(*_schema(msg_type))
    rng = np.random.default_rng(3)
    for seed, msg in [*enumerate(_samples(msg_type))] * 3:
        data = bytearray(rclpy_serialization.serialize_message(msg))
        walked = CdrPadding(*_schema(msg_type))(bytes(data))
        for i in _padding_bytes(msg_type, walked):  # new garbage in every padding byte
            data[i] = int(rng.integers(1, 256))
        assert reused(bytes(data)) == walked, f"{msg_type.__name__}#{seed}"


def _padding_bytes(msg_type, clean: bytes) -> list[int]:
    """The bytes a full walk sets back to zero when they are not (each tried alone)."""
    out = []
    for i in range(4, len(clean)):
        if clean[i] != 0:
            continue
        trial = bytearray(clean)
        trial[i] = 0xFF
        try:
            if CdrPadding(*_schema(msg_type))(bytes(trial)) == clean:
                out.append(i)
        except CdrError:
            pass
    return out


def test_a_layout_of_the_same_size_with_other_lengths_is_walked_again():
    # Two strings whose lengths trade places: the same size, the padding before the float64 elsewhere.
    text = "string a\nstring b\nfloat64 x"

    def cdr(a: bytes, b: bytes, garbage: int) -> bytes:
        body = len(a).to_bytes(4, "little") + a
        body += bytes([garbage]) * (-len(body) % 4) + len(b).to_bytes(4, "little") + b
        body += bytes([garbage]) * (-len(body) % 8) + np.array([1.5], "<f8").tobytes()
        return b"\x00\x01\x00\x00" + body

    padding = CdrPadding("p/msg/T", text)
    first, second = cdr(b"abcde\0", b"x\0", 0xAA), cdr(b"x\0", b"abcde\0", 0xBB)
    assert len(first) == len(second)
    assert padding(first) == cdr(b"abcde\0", b"x\0", 0)
    assert padding(second) == cdr(b"x\0", b"abcde\0", 0)
    assert padding(first) == cdr(b"abcde\0", b"x\0", 0)


@pytest.mark.parametrize("msg_type", TYPES, ids=lambda c: c.__name__)
def test_a_corrupt_length_is_an_error_not_a_longer_buffer(msg_type):
    """Each string or sequence length in turn made huge: the walk stops with CdrError (it used to extend
    the buffer while aligning past its end, until memory ran out)."""
    msg = _samples(msg_type)[2]
    clean = rclpy_serialization.serialize_message(msg)
    walker = CdrPadding(*_schema(msg_type))
    walker(clean)
    for pos, _ in walker._layout.lengths:  # the lengths the walk read
        bad = bytearray(clean)
        bad[pos:pos + 4] = (0xFFFFFFF0).to_bytes(4, "little")
        with pytest.raises(CdrError):
            CdrPadding(*_schema(msg_type))(bytes(bad))


def test_padding_is_exactly_the_alignment_bytes():
    # uint8 c, then float64 b (7 bytes to align), then a string of 2 + NUL and a float32 (1 byte), then the
    # serializer's tail to a multiple of 4 (none here).
    text = "uint8 c\nfloat64 b\nstring s\nfloat32 f"
    body = (b"\x07" + b"\xaa" * 7 + np.array([1.5], "<f8").tobytes() + (3).to_bytes(4, "little") + b"hi\0"
            + b"\xbb" + np.array([2.0], "<f4").tobytes())
    clean = CdrPadding("p/msg/T", text)(b"\x00\x01\x00\x00" + body)
    expect = (b"\x07" + b"\0" * 7 + np.array([1.5], "<f8").tobytes() + (3).to_bytes(4, "little") + b"hi\0"
              + b"\0" + np.array([2.0], "<f4").tobytes())
    assert clean == b"\x00\x01\x00\x00" + expect
    with pytest.raises(CdrError):
        CdrPadding("p/msg/T", text)(b"\x00\x01\x00\x00\x07")


def test_big_endian():
    text = "int32 a\nfloat64 b\nstring s\nfloat64[] v\nuint8 c\nint64[2] w"
    d = CdrDecoder("p/msg/T", text)
    be = (b"\x00\x00\x00\x00" + (5).to_bytes(4, "big") + b"\0" * 4 + np.array([1.5], ">f8").tobytes()
          + (3).to_bytes(4, "big") + b"hi\0" + b"\0" + (2).to_bytes(4, "big") + b"\0" * 4
          + np.array([2.0, -1.0], ">f8").tobytes() + b"\x07" + b"\0" * 7 + np.array([4, -4], ">i8").tobytes())
    out = d.decode(be)
    assert (out["a"], out["b"], out["s"], out["c"]) == (5, 1.5, "hi", 7)
    np.testing.assert_array_equal(out["v"], [2.0, -1.0])
    np.testing.assert_array_equal(out["w"], [4, -4])


def test_bad_bytes_are_one_error():
    d = CdrDecoder("p/msg/T", "float64[] v")
    with pytest.raises(CdrError, match="past the end"):
        d.decode(b"\x00\x01\x00\x00" + (1000).to_bytes(4, "little") + b"\0" * 8)
    with pytest.raises(CdrError, match="encapsulation"):
        d.decode(b"\x00\x07\x00\x00")
    with pytest.raises(CdrError, match="does not define"):
        CdrDecoder("p/msg/T", "q/Missing m")
