"""Message types and QoS as rosbag2 records them: ``ros2msg`` schemas, RIHS01 hashes, QoS profiles."""

from __future__ import annotations

import json
import os
import sys
from dataclasses import dataclass
from pathlib import Path

from rotor_rig.errors import BagError

__all__ = ["INFINITE_NS", "MessageDefinition", "QosProfile", "message_definition"]

#: rmw's infinite duration (INT64_MAX ns); Jazzy writes it as sec 9223372036, nsec 854775807.
INFINITE_NS = 2**63 - 1
_PRIMITIVES = frozenset(
    "bool byte char float32 float64 int8 uint8 int16 uint16 int32 uint32 int64 uint64 string wstring".split()
)
_SEPARATOR = "=" * 80


@dataclass(frozen=True)
class QosProfile:
    """The QoS a publisher offered, as rosbag2 records it per topic.

    Parameters
    ----------
    history : {"keep_last", "keep_all", "system_default", "unknown"}
    depth : int
        History depth (messages).
    reliability : {"reliable", "best_effort", "system_default", "best_available", "unknown"}
    durability : {"volatile", "transient_local", "system_default", "best_available", "unknown"}
    deadline_ns, lifespan_ns, liveliness_lease_duration_ns : int
        Durations (ns); :data:`INFINITE_NS` is rmw's "infinite", the default.
    liveliness : {"automatic", "manual_by_topic", "system_default", "best_available", "unknown"}
    avoid_ros_namespace_conventions : bool
    """

    history: str = "keep_last"
    depth: int = 10
    reliability: str = "reliable"
    durability: str = "volatile"
    deadline_ns: int = INFINITE_NS
    lifespan_ns: int = INFINITE_NS
    liveliness: str = "automatic"
    liveliness_lease_duration_ns: int = INFINITE_NS
    avoid_ros_namespace_conventions: bool = False

    def __post_init__(self) -> None:
        allowed = {
            "history": {"keep_last", "keep_all", "system_default", "unknown"},
            "reliability": {"reliable", "best_effort", "system_default", "best_available", "unknown"},
            "durability": {"volatile", "transient_local", "system_default", "best_available", "unknown"},
            "liveliness": {"automatic", "manual_by_topic", "system_default", "best_available", "unknown"},
        }
        for key, values in allowed.items():
            if getattr(self, key) not in values:
                raise BagError(f"QoS {key} = {getattr(self, key)!r}: expected one of {sorted(values)}")
        for key in ("deadline_ns", "lifespan_ns", "liveliness_lease_duration_ns", "depth"):
            if not 0 <= getattr(self, key) <= INFINITE_NS:
                raise BagError(f"QoS {key} = {getattr(self, key)!r}: expected an int in [0, 2**63 - 1]")

    def to_dict(self) -> dict[str, object]:
        """The profile as rosbag2 Jazzy (metadata version 9) serialises it, keys in its order."""

        def duration(ns: int) -> dict[str, int]:
            sec, nsec = divmod(ns, 1_000_000_000)
            return {"sec": sec, "nsec": nsec}

        return {
            "history": self.history,
            "depth": self.depth,
            "reliability": self.reliability,
            "durability": self.durability,
            "deadline": duration(self.deadline_ns),
            "lifespan": duration(self.lifespan_ns),
            "liveliness": self.liveliness,
            "liveliness_lease_duration": duration(self.liveliness_lease_duration_ns),
            "avoid_ros_namespace_conventions": self.avoid_ros_namespace_conventions,
        }


@dataclass(frozen=True)
class MessageDefinition:
    """A message type's schema as rosbag2 stores it.

    Parameters
    ----------
    msgtype : str
        Canonical name, ``pkg/msg/Type``.
    text : str
        ``ros2msg`` schema: the type's ``.msg`` text, then each nested type's.
    type_hash : str
        ``RIHS01_...`` from the type's ``.json``; empty when the share directory has no ``.json``.
    """

    msgtype: str
    text: str
    type_hash: str


def _share_dirs() -> list[Path]:
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    prefixes.append(sys.prefix)
    return [Path(p) / "share" for p in dict.fromkeys(prefixes)]


def _split_type(msgtype: str) -> tuple[str, str]:
    parts = msgtype.split("/")
    if len(parts) == 3 and parts[1] == "msg" and all(parts):
        return parts[0], parts[2]
    if len(parts) == 2 and all(parts):
        return parts[0], parts[1]
    raise BagError(f"message type {msgtype!r}: expected 'pkg/msg/Type' (or 'pkg/Type')")


def _find_msg(pkg: str, name: str, shares: list[Path]) -> Path:
    for share in shares:
        path = share / pkg / "msg" / f"{name}.msg"
        if path.is_file():
            return path
    searched = ", ".join(str(s) for s in shares)
    raise BagError(f"unknown message type {pkg}/msg/{name}: no {pkg}/msg/{name}.msg under {searched}")


def _nested_types(text: str, pkg: str) -> list[tuple[str, str]]:
    """The (pkg, Type) of every non-primitive field of a .msg text, in order of appearance."""
    found = []
    for line in text.splitlines():
        tokens = line.split("#", 1)[0].split()
        if len(tokens) < 2 or "=" in tokens[1]:
            # Constants ("int32 FOO=1") are always primitive; blank and comment lines have no type.
            continue
        base = tokens[0].split("[", 1)[0].split("<=", 1)[0]
        if base in _PRIMITIVES:
            continue
        if "/" in base:
            found.append(_split_type(base))
        elif base == "Header":
            found.append(("std_msgs", "Header"))
        else:
            found.append((pkg, base))  # a bare name is a type of the same package
    return found


def message_definition(msgtype: str) -> MessageDefinition:
    """Resolve a message type's ``ros2msg`` schema and RIHS01 hash from the installed share directories.

    Parameters
    ----------
    msgtype : str
        ``pkg/msg/Type`` or ``pkg/Type``.

    Returns
    -------
    MessageDefinition

    Raises
    ------
    BagError
        The type or one of its nested types has no ``.msg`` under ``$AMENT_PREFIX_PATH`` or ``sys.prefix``.
    """
    shares = _share_dirs()
    pkg, name = _split_type(msgtype)
    root = _find_msg(pkg, name, shares)
    seen = {(pkg, name)}

    def expand(text: str, context: str) -> str:
        # As rosbag2's LocalMessageDefinitionSource: a type's text as it is, then each dependency not yet
        # seen, in sorted order, behind "\n", the 80 "=" line and "MSG: pkg/Type", expanded depth first.
        parts = [text]
        for dep in sorted(set(_nested_types(text, context))):
            if dep in seen:
                continue
            seen.add(dep)
            parts.append(f"\n{_SEPARATOR}\nMSG: {dep[0]}/{dep[1]}\n")
            parts.append(expand(_find_msg(*dep, shares).read_text(), dep[0]))
        return "".join(parts)

    full_text = expand(root.read_text(), pkg)

    canonical = f"{pkg}/msg/{name}"
    type_hash = ""
    json_path = root.with_suffix(".json")
    if json_path.is_file():
        hashes = json.loads(json_path.read_text()).get("type_hashes", [])
        type_hash = next((h["hash_string"] for h in hashes if h.get("type_name") == canonical), "")
    return MessageDefinition(canonical, full_text, type_hash)
