"""What a rig bag says about itself: the log time of each message, and the machine it was recorded on.

Log time
--------
For the rig's own data the MCAP log time is the simulation time the message stands for, never the moment a
recorder happened to receive it: the bag is then the same however loaded the host was, and tools that
schedule by log time (Foxglove's timeline, ``ros2 bag play``, ``rotor-rig play``) replay /clock and the
streams at their true pace. `head_stamp_ns` reads that time from the raw CDR: every rig type but
``SpeedCommand`` opens with a ``builtin_interfaces/Time`` (``std_msgs/Header.stamp``, or ``Clock.clock``), so
it is the 8 bytes after the 4-byte encapsulation header. `has_head_stamp` tells from a type's ``.msg`` text
whether it opens so. Messages without one keep their receive time (on the rig's clock).

The machine
-----------
`machine_record` is the effective configuration of a run (preset, ``--config`` file, ``--set`` overrides,
the resulting TOML, the probe setup, the start fault schedule) as a ``str -> str`` map, stored by
`rotor_rig.bag.BagWriter` twice: as the MCAP metadata record `CONFIG_RECORD` and as ``custom_data`` in
``metadata.yaml``. `read_machine` reads it back (from either), `bag_config` turns it into the `RigConfig`
that ``diagnose``, ``score`` and ``view`` use, with ``--config`` / ``--set`` of the command line on top.
"""

from __future__ import annotations

import json
import os
import struct
import tomllib
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

from rotor_rig.errors import BagError

if TYPE_CHECKING:
    from rotor_rig.config import RigConfig

__all__ = ["CONFIG_RECORD", "bag_config", "has_head_stamp", "head_stamp_ns", "machine_record", "read_machine"]

#: Name of the MCAP metadata record (and the key prefix of ``custom_data``) holding the machine.
CONFIG_RECORD = "rotor_rig_config"
_KEYS = ("version", "preset", "config_file", "overrides", "config_toml", "probe_setup", "faults")
_TIME_TYPES = frozenset({"std_msgs/Header", "Header", "std_msgs/msg/Header", "builtin_interfaces/Time",
                         "builtin_interfaces/msg/Time"})
_LE = struct.Struct("<iI")
_BE = struct.Struct(">iI")


def has_head_stamp(msg_text: str) -> bool:
    """Whether a ``.msg`` text's first field is a ``std_msgs/Header`` or a ``builtin_interfaces/Time``.

    >>> has_head_stamp("# c\\nstd_msgs/Header header\\nfloat64 x")
    True
    >>> has_head_stamp("string command\\nfloat64 target_rpm")
    False
    """
    for line in msg_text.splitlines():
        tokens = line.split("#", 1)[0].split()
        if len(tokens) >= 2 and "=" not in line.split("#", 1)[0]:
            return tokens[0] in _TIME_TYPES
    return False


def head_stamp_ns(data: bytes | bytearray | memoryview) -> int | None:
    """The ``builtin_interfaces/Time`` that opens a CDR message (ns), or None when there is no valid one.

    Reads 12 bytes: the encapsulation header (its second byte says the byte order: odd little-endian) and
    ``int32 sec``, ``uint32 nanosec``. A negative second or ``nanosec >= 1e9`` gives None.

    >>> head_stamp_ns(bytes([0, 1, 0, 0]) + (3).to_bytes(4, "little") + (5).to_bytes(4, "little"))
    3000000005
    """
    if len(data) < 12 or data[0] != 0:
        return None
    sec, nsec = (_LE if data[1] & 1 else _BE).unpack_from(data, 4)
    if sec < 0 or nsec >= 1_000_000_000:
        return None
    return sec * 1_000_000_000 + nsec


def machine_record(cfg: RigConfig, *, config_file: str | os.PathLike[str] | None = None,
                   overrides: Sequence[str] = (), probe_setup: Mapping[str, Any] | None = None,
                   faults: str = "") -> dict[str, str]:
    """The effective configuration of a run as the ``str -> str`` map a bag stores.

    Parameters
    ----------
    cfg : RigConfig
        The configuration in force (preset, then ``config_file``, then ``overrides``).
    config_file : path, optional
        The ``--config`` file it came from (recorded by name; its content is in the TOML).
    overrides : sequence of str
        The ``--set`` strings, in order.
    probe_setup : mapping, optional
        The probes and what they add (``probes`` as ``NAME:NODE:ANGLE_DEG`` strings, empty for the default
        probes of the configuration, `rotor_rig.probes.default_probes`; ``noise_m``, ``runout_m``,
        ``runout_phase_deg``, ``gap_voltage``, ``seed``); the default setup when omitted. Must be
        JSON-serialisable.
    faults : str
        The fault schedule the run started with, in the text form of ``--faults`` (``T:KEY=VALUE[/RAMP_S]``
        entries, comma- or line-separated; `rotor_rig.faults.parse_faults` reads it back); "" for none. Live
        faults are in the bag's /rig/fault_schedule.

    Returns
    -------
    dict of str to str
        Keys ``version``, ``preset``, ``config_file``, ``overrides`` (JSON list), ``config_toml`` (the whole
        effective configuration, `rotor_rig.config.config_to_toml`), ``probe_setup`` (JSON) and ``faults``.
    """
    from rotor_rig import __version__
    from rotor_rig.config import DEFAULT_PRESET, config_to_toml

    if probe_setup is None:
        probe_setup = {"probes": [], "noise_m": 0.0, "runout_m": [], "runout_phase_deg": [],
                       "gap_voltage": False, "seed": 0}
    try:
        setup_json = json.dumps(dict(probe_setup), sort_keys=True, allow_nan=False)
    except (TypeError, ValueError) as e:
        raise BagError(f"probe_setup {probe_setup!r}: not JSON-serialisable ({e})") from None
    return {"version": __version__, "preset": DEFAULT_PRESET,
            "config_file": str(Path(config_file).resolve()) if config_file else "",
            "overrides": json.dumps([str(o) for o in overrides]), "config_toml": config_to_toml(cfg),
            "probe_setup": setup_json, "faults": str(faults)}


def read_machine(path: str | os.PathLike[str]) -> dict[str, str] | None:
    """The machine record of a recording (:func:`rotor_rig.bag.reader.resolve_bag` forms), or None.

    Looked for in ``metadata.yaml``'s ``custom_data`` first (cheap), then in the MCAP metadata record
    `CONFIG_RECORD` of each file (summary index, else a scan of the file).
    """
    from rotor_rig.bag.reader import bag_files, resolve_bag

    where = resolve_bag(path)
    meta = where / "metadata.yaml" if where.is_dir() else where.parent / "metadata.yaml"
    try:
        info = yaml.safe_load(meta.read_text(encoding="utf-8"))["rosbag2_bagfile_information"]
        custom = info.get("custom_data") or {}
        prefix = f"{CONFIG_RECORD}."
        found = {k[len(prefix):]: str(v) for k, v in custom.items() if str(k).startswith(prefix)}
        if "config_toml" in found:
            return found
    except (OSError, KeyError, TypeError, AttributeError, yaml.YAMLError):
        pass
    for file in bag_files(where):
        found = _mcap_metadata(file)
        if found is not None:
            return found
    return None


def _mcap_metadata(file: Path) -> dict[str, str] | None:
    from mcap.reader import make_reader
    from mcap.records import Metadata
    from mcap.stream_reader import StreamReader

    try:
        with file.open("rb") as f:
            for rec in make_reader(f).iter_metadata():
                if rec.name == CONFIG_RECORD:
                    return dict(rec.metadata)
            return None
    except Exception:  # noqa: BLE001 - no usable summary (a cut file): scan the records instead
        pass
    try:
        with file.open("rb") as f:
            for rec in StreamReader(f, emit_chunks=True).records:  # chunks not decompressed
                if isinstance(rec, Metadata) and rec.name == CONFIG_RECORD:
                    return dict(rec.metadata)
    except Exception:  # noqa: BLE001, S110 - the damage is reported by whoever reads the messages
        pass
    return None


def bag_config(path: str | os.PathLike[str], config_file: str | os.PathLike[str] | None = None,
               overrides: Sequence[str] = (), *, warn: Callable[[str], None] | None = None) -> RigConfig:
    """The configuration a recording was made with, then ``config_file`` and ``overrides`` on top of it.

    A recording without a machine record (an old or a foreign bag) falls back to the preset (with
    ``config_file`` and ``overrides``), after one line to ``warn``.

    Raises
    ------
    ConfigError
        A bad ``config_file`` or override (as `rotor_rig.config.load_config`).
    BagError
        The recorded configuration does not load (a damaged record).
    """
    from rotor_rig.config import config_from_dict, load_config, parse_override
    from rotor_rig.errors import ConfigError

    machine = read_machine(path)
    if machine is None:
        if warn is not None:
            warn(f"{path}: no recorded configuration ({CONFIG_RECORD}); using the preset"
                 + (" with --config/--set" if config_file or overrides else ""))
        return load_config(config_file, overrides)
    try:
        cfg = config_from_dict(tomllib.loads(machine["config_toml"]))
    except (KeyError, tomllib.TOMLDecodeError, ConfigError) as e:
        why = " ".join(str(e).split())
        raise BagError(f"{path}: the recorded configuration does not load ({why})") from None
    if config_file is not None:
        load_config(config_file)  # the file's own errors, with --config named
        data = tomllib.loads(Path(config_file).read_text(encoding="utf-8"))
        cfg = cfg.with_overrides({f"{s}.{k}": v for s, sec in data.items() if isinstance(sec, Mapping)
                                  for k, v in sec.items()})
    for text in overrides:
        cfg = cfg.with_overrides(dict([parse_override(text)]))
    return cfg
