"""The rig commands' defaults and the checks of their input, run before any process starts (each a
`ConfigError` naming the flag): real-time factor, speed profile, run directory; and the files of the run
directory that pass long inputs to the nodes (the profile, the fault schedule).
"""

from __future__ import annotations

import datetime as _dt
import math
from pathlib import Path
from typing import TYPE_CHECKING

from ...config import RigConfig
from ...errors import ConfigError
from ...output_paths import check_output_dir
from .._common import new_run_dir

if TYPE_CHECKING:
    from ...faults import FaultSchedule

DEFAULT_RUN_PROFILE = "hold:1000:2,ramp:5200:500,hold:5200:10,ramp:8000:500,hold:8000:2"
DEFAULT_RUN_RTF = 5.0
DEFAULT_UP_RTF = 1.0
DEFAULT_START_RPM = 3000.0
DEFAULT_CMD_TIMEOUT_S = 5.0
MAX_RTF = 1000.0
DEFAULT_VIEW_PORT = 9090
PROFILE_HELP = "'default', segment text such as hold:2500:20,ramp:6000:1000, or a file of segments"
MAX_PATH_CHARS = 4096  # PATH_MAX: longer text is never a file name


def check_rtf(rtf: float) -> float:
    """``--rtf``: a real-time factor in [0, MAX_RTF], 0 meaning as fast as possible."""
    if not (math.isfinite(rtf) and 0 <= rtf <= MAX_RTF):
        raise ConfigError("--rtf", rtf, f"a real-time factor in [0, {MAX_RTF:g}] (0: as fast as possible)")
    return float(rtf)


def profile_text(arg: str) -> str:
    """``default``, a file of segments (one per line or comma-separated, ``#`` comments) or segment text.

    Text that names an existing file is read as one; other text holding ``:`` or ``,`` is segment text
    (checked by `check_profile`); anything else is refused here, naming ``--profile`` and what is wrong.
    """
    from ...speed_command import excerpt

    if arg == "default":
        return DEFAULT_RUN_PROFILE
    if not arg.strip():
        raise ConfigError("--profile", arg, f"empty: {PROFILE_HELP}")
    path = Path(arg)
    if _is_file(path, arg):
        try:
            raw = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as e:
            why = e.strerror if isinstance(e, OSError) else "not UTF-8 text"
            raise ConfigError("--profile", arg, f"a readable file of segments ({why})") from None
        parts = []
        for line in raw.splitlines():
            line = line.split("#", 1)[0]
            parts += [p.strip() for p in line.split(",") if p.strip()]
        if not parts:
            raise ConfigError("--profile", arg, "a file with at least one segment, e.g. hold:2500:20 (it has "
                                                "none)")
        return ",".join(parts)
    if ":" in arg or "," in arg:
        return arg
    if len(arg) <= MAX_PATH_CHARS and path.is_dir():
        raise ConfigError("--profile", arg, f"a file, not a directory: {PROFILE_HELP}")
    raise ConfigError("--profile", excerpt(arg), f"neither segment text nor an existing file: {PROFILE_HELP}")


def _is_file(path: Path, arg: str) -> bool:
    """Whether ``arg`` names an existing file; text too long for a path (ENAMETOOLONG) or with a NUL does
    not."""
    if len(arg) > MAX_PATH_CHARS:
        return False
    try:
        return path.is_file()
    except (OSError, ValueError):
        return False


def check_profile(text: str, cfg: RigConfig, start_rpm: float | None = None) -> float:
    """Check the profile as the speed node will (segments, the rig's speed and rate limits); return its
    duration (s)."""
    from ...speed import Hold, SpeedProfile
    from ...speed_command import SpeedCommand, SpeedCommander, SpeedLimits, excerpt, parse_profile

    segments = parse_profile(text, "--profile")
    lim = SpeedLimits.from_config(cfg)
    first = segments[0]
    start = first.speed_rpm if isinstance(first, Hold) else start_rpm
    if start is None:
        raise ConfigError("--profile", excerpt(text), "a profile starting with a hold segment, e.g. "
                                                      "hold:1000:2,...")
    if not (math.isfinite(start) and lim.min_rpm <= start <= lim.max_rpm):
        raise ConfigError("--profile", excerpt(text), f"a start speed in [{lim.min_rpm:g}, {lim.max_rpm:g}] "
                                                      "rpm (solver.min_speed_rpm, solver.max_speed_rpm)")
    result = SpeedCommander(lim, start, 0.0).apply(SpeedCommand("profile", profile=text), 0.0)
    if not result.accepted:
        raise ConfigError("--profile", excerpt(text), result.reason)
    return SpeedProfile.from_segments(segments, start_rpm=start).duration_s


def write_profile(run_dir: Path, text: str) -> str:
    """Write the profile to ``run_dir/profile.txt`` for the speed node's ``profile_file`` parameter; return
    its absolute path. A file, not a ``-p profile:=...`` argument: a long profile passes validation but
    exceeds the kernel's limit on one argument (``[Errno 7] Argument list too long``)."""
    path = (run_dir / "profile.txt").resolve()
    path.write_text(text + "\n", encoding="utf-8")
    return str(path)


def write_faults(run_dir: Path, schedule: FaultSchedule) -> str:
    """Write the start fault schedule to ``run_dir/faults.txt``, one entry per line, for the simulator's and
    the recorder's ``faults_file`` parameter (a file, as the profile: 10 000 entries exceed the limit on one
    argument); return its absolute path."""
    path = (run_dir / "faults.txt").resolve()
    path.write_text("".join(f"{e.text()}\n" for e in schedule.entries), encoding="utf-8")
    return str(path)


def utc_run_dir(root: Path = Path("recordings")) -> Path:
    """``recordings/<YYYYmmddTHHMMSSZ>`` (UTC), with ``-2``, ``-3``... if two runs start in one second."""
    return new_run_dir(root, _dt.datetime.now(_dt.UTC).strftime("%Y%m%dT%H%M%SZ"))


def prepare_run_dir(out: Path | None, flag: str) -> Path:
    """The run directory ``out`` (default ``recordings/<UTC time>``), created; checked first so that a path
    that cannot be written is a ConfigError naming ``flag``, not a bare ``[Errno 20]``."""
    if out is None:
        check_output_dir(Path("recordings"), flag)
        return utc_run_dir()
    bag = out / "bag"
    check_output_dir(out, flag)
    if bag.exists() and (not bag.is_dir() or any(bag.iterdir())):
        raise ConfigError(flag, str(out), f"a directory without a recording in it ({bag} exists)")
    out.mkdir(parents=True, exist_ok=True)
    return out

