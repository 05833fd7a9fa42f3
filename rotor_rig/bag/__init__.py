"""Record raw CDR messages into a rosbag2 bag directory (MCAP storage) that survives a crash.

A bag is a directory ``<path>/`` holding ``<name>_0.mcap`` and ``metadata.yaml``, in the layout Jazzy's
rosbag2 writes (``metadata.yaml`` version 9): MCAP profile ``ros2``, schemas ``ros2msg`` (the ``.msg`` text of
the type, then each nested type behind a line of 80 ``=`` and ``MSG: pkg/Type``), message encoding ``cdr``,
channel metadata ``offered_qos_profiles`` and ``topic_type_hash``, a ``rosbag2`` metadata record holding
``serialized_metadata``, and zstd chunks. Messages are stored as the bytes given; nothing is deserialised.

Crash safety
------------
The file is kept a complete, indexed MCAP at every *commit*. A commit truncates the file back to the end of
its data section (dropping the previous summary), appends in one ``write`` the chunks closed since the
previous commit, the open chunk, the Schema and Channel records of new topics, then a new ``rosbag2``
metadata record, DataEnd, a full summary (schemas, channels, chunk indexes, statistics, summary offsets) and
the footer, and finally replaces ``metadata.yaml`` atomically (temporary file, then ``os.replace``). Commits
happen

- at least every ``flush_interval_s`` while messages wait, checked by every ``write`` and by a background
  thread (so a topic that goes quiet is committed too),
- on ``add_topic`` (so ``metadata.yaml`` always names every topic the MCAP holds),
- on ``flush()`` and ``close()``.

Guarantee:

- ``close()``, leaving a ``with`` block (normally or by an exception, including the ``KeyboardInterrupt`` of
  Ctrl-C or a ``SystemExit`` raised by a signal handler) loses nothing: every message ``write`` accepted is in
  the bag.
- After ``kill -9`` (the OS keeps the page cache, so no fsync is needed for this case), every message whose
  ``write`` returned more than ``flush_interval_s`` earlier (plus the background thread's scheduling delay,
  a few ms) is in the bag, and the bag opens as it is with rosbags, mcap and rosbag2 readers, unless the
  process died inside the short commit ``write`` itself (about a millisecond per second of data). Then the
  file lacks its footer and :func:`recover_bag` makes it readable again, keeping every chunk written whole.
- After a power loss or an OS crash the same holds only with ``fsync=True`` (each commit then calls
  ``os.fsync`` on the MCAP and on ``metadata.yaml``).

The price is that each commit rewrites the summary, whose chunk indexes grow by about 130 bytes per chunk
(one chunk a second or more while data flows). Past ``max_interim_index_bytes`` (1 MiB, about two hours)
commits leave the chunk indexes out until ``close()``: the extra writes stay under about 1 MB a second, and
a bag killed after that point reads by a linear scan (rosbags then needs log times in order) or is fully
re-indexed by :func:`recover_bag`.
"""

from __future__ import annotations

from rotor_rig.bag.recover import recover_bag
from rotor_rig.bag.types import INFINITE_NS, MessageDefinition, QosProfile, message_definition
from rotor_rig.bag.writer import BagWriter

__all__ = ["INFINITE_NS", "BagWriter", "MessageDefinition", "QosProfile", "message_definition", "recover_bag"]
