"""Events files (`rotor_rig.diagnostics.event_io`): the ``diagnose --json`` schema read back, both file
forms, and one clear error per malformed entry."""

from __future__ import annotations

import json

import numpy as np
import pytest

from rotor_rig.diagnostics import Event
from rotor_rig.diagnostics.event_io import event_from_json, event_to_json, read_events_file
from rotor_rig.errors import ConfigError

EVENTS = [Event("rub", "disk2", 1.25, 1.75, None, 12, 1.5, "rub score 1.5"),
          Event("oil_whirl", "brg1", 2.0, None, 0.47, 40, 3e-6, "forward line"),
          Event("sensor_fault", "keyphasor", 3.0, 3.0)]


def test_json_round_trip_is_exact() -> None:
    for e in EVENTS:
        assert event_from_json(json.loads(json.dumps(event_to_json(e))), "x") == e
    minimal = event_from_json({"condition": "crack", "onset_s": np.float32(4.5), "clear_s": None,
                               "probe": "machine", "run": "ignored"}, "x")
    assert minimal == Event("crack", "machine", 4.5)


def test_both_file_forms_give_the_same_runs(tmp_path) -> None:
    doc = {"a": [event_to_json(e) for e in EVENTS], "b": []}
    (tmp_path / "e.json").write_text(json.dumps(doc))
    lines = "".join(json.dumps({"run": "a", **event_to_json(e)}) + "\n\n" for e in EVENTS)
    (tmp_path / "e.jsonl").write_text(lines)
    assert read_events_file(tmp_path / "e.json") == {"a": EVENTS, "b": []}
    assert read_events_file(tmp_path / "e.jsonl") == {"a": EVENTS}


@pytest.mark.parametrize(("text", "names"), [
    ('{"a": [{"condition": "wobble", "onset_s": 1, "clear_s": null, "probe": "disk2"}]}',
     "condition 'wobble'"),
    ('{"a": [{"condition": "rub", "clear_s": null, "probe": "disk2"}]}', "'onset_s'"),
    ('{"a": [{"condition": "rub", "onset_s": "soon", "clear_s": null, "probe": "disk2"}]}',
     "onset_s = 'soon'"),
    ('{"a": [{"condition": "rub", "onset_s": 2, "clear_s": 1, "probe": "disk2"}]}', "clear_s = 1"),
    ('{"a": [{"condition": "rub", "onset_s": NaN, "clear_s": null, "probe": "disk2"}]}',
     "onset_s = nan"),
    ('{"a": {"condition": "rub"}}', "run 'a'"),
    ('[1, 2]', "a JSON object keyed by run name"),
    ('{"run": "a", "condition": "rub", "onset_s": 1, "clear_s": null, "probe": "disk2"}\n{', "line 2"),
    ('{"condition": "rub", "onset_s": 1, "clear_s": null, "probe": "disk2"}\n{"x": 1}', "'run' field"),
])
def test_a_malformed_entry_is_one_line_naming_it(tmp_path, text: str, names: str) -> None:
    f = tmp_path / "bad.json"
    f.write_text(text)
    with pytest.raises(ConfigError) as info:
        read_events_file(f)
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith("--events") and names in msg, msg
    assert str(f) in msg


def test_a_missing_file_is_one_line(tmp_path) -> None:
    with pytest.raises(ConfigError, match="readable events file"):
        read_events_file(tmp_path / "none.json")
