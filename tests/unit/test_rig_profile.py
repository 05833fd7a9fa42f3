"""``--profile`` of ``rotor-rig run`` / ``up`` and the speed commander's profile reasons (issue 10, item 15):
each bad profile gets one line naming ``--profile`` and what is wrong, quoting at most an excerpt.

In-process: the checks run before anything ROS starts.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from rotor_rig import cli
from rotor_rig.errors import ConfigError
from rotor_rig.speed_command import (
    EXCERPT_CHARS,
    SpeedCommand,
    SpeedCommander,
    SpeedLimits,
    excerpt,
    parse_profile,
)


def _run(capsys: pytest.CaptureFixture[str], tmp_path: Path, profile: str) -> tuple[int, str]:
    code = cli.main(["run", "--profile", profile, "--out", str(tmp_path / "never")])
    err = capsys.readouterr().err
    assert not (tmp_path / "never").exists()  # refused before any run directory or process
    return code, err


@pytest.mark.parametrize(("profile", "says"), [
    ("", "empty"),
    ("   ", "empty"),
    (",,,", "no segment"),
    ("hold:2000:1,,ramp:3000:500", "segment 2 of 3 is empty"),
    ("hold:2000:1,jump:3000", "segment 2 of 2 ('jump:3000')"),
    ("hold:2000:1,ramp:3000:-5", "segment 2 of 2 ('ramp:3000:-5'): ramp rate must be > 0"),
    ("no_such_profile_file.txt", "neither segment text nor an existing file"),
])
def test_bad_profiles_say_what_is_wrong(capsys, tmp_path, profile, says) -> None:
    code, err = _run(capsys, tmp_path, profile)
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert "--profile" in err and says in err, err
    assert "Is a directory" not in err and "No such file" not in err and "Errno" not in err


def test_a_directory_is_not_a_profile_file(capsys, tmp_path) -> None:
    code, err = _run(capsys, tmp_path, str(tmp_path))
    assert code == 2 and "--profile" in err and "not a directory" in err, err


def test_a_long_profile_text_is_not_tried_as_a_file_name(capsys, tmp_path) -> None:
    """Text longer than a path (it used to reach open() and fail with [Errno 36] File name too long) is
    segment text; its error quotes an excerpt, not the whole text."""
    text = ",".join(["hold:2000:1"] * 20_000 + ["jump:1"])
    code, err = _run(capsys, tmp_path, text)
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "segment 20001 of 20001 ('jump:1')" in err and "Errno" not in err, err[:300]
    assert len(err) < 400, len(err)
    # Without ":" or "," either: still not a file name, and not echoed whole.
    code, err = _run(capsys, tmp_path, "x" * 100_000)
    assert code == 2 and "neither segment text nor an existing file" in err and len(err) < 400, err[:300]


def test_a_profile_file_of_comments_only_is_refused(capsys, tmp_path) -> None:
    f = tmp_path / "p.txt"
    f.write_text("# nothing here\n\n")
    code, err = _run(capsys, tmp_path, str(f))
    assert code == 2 and "--profile" in err and "at least one segment" in err, err


def test_the_commander_quotes_an_excerpt_of_a_rejected_profile() -> None:
    """A 100 000-character bad profile sent as a command: the rejection reason (SpeedStatus.reason on
    /rig/speed_status) names the bad segment and quotes a short excerpt."""
    lim = SpeedLimits(100.0, 12_000.0, 2000.0, 5000.0)
    text = "hold:2000:1," * 8_000 + "hold:2000"
    assert len(text) > 90_000
    result = SpeedCommander(lim, 2000.0).apply(SpeedCommand("profile", profile=text), 0.0)
    assert not result.accepted
    assert "segment 8001 of 8001 ('hold:2000')" in result.reason, result.reason
    assert len(result.reason) < 300, len(result.reason)


def test_excerpt_and_parse_profile() -> None:
    assert excerpt("a" * EXCERPT_CHARS) == "a" * EXCERPT_CHARS
    assert excerpt("a" * 1000).endswith("... (1000 characters)")
    assert len(parse_profile("hold:2000:1,ramp:3000:500")) == 2
    with pytest.raises(ConfigError, match="profile"):
        parse_profile("hold:2000:1,")
