"""A baseline detector, scored the way any offline detector is (`rotor_rig.scoring.score_detector`).

It sees what a monitoring system sees (`rotor_rig.recording.open`: probe channels, keyphasor, speed, the
machine's design data) and uses three textbook rules, per revolution between keyphasor pulses. Each event's
onset is the instant the rule decides (the scoring adds nothing to it):

* ``rub``: the orbit at the rub plane reaches RUB_FRACTION of the design stator gap for RUB_REVS revolutions
  running (an amplitude rule: it cannot tell a large unbalance orbit from contact);
* ``sensor_fault`` at the keyphasor: a pulse interval longer than KP_LATE periods of the speed reading;
* ``unbalance_change``: at a steady speed, the 1X vector of at least half the probes, averaged over
  STEP_REVS revolutions, moves by more than STEP_FRACTION of itself between one average and the next.

Run it over the scenario suite (``rotor-rig scenarios --out recordings/scenarios`` first)::

    python examples/baseline_detector.py recordings/scenarios
"""

from __future__ import annotations

import sys

import numpy as np

RUB_FRACTION = 0.9
RUB_REVS = 3
KP_LATE = 1.5
STEP_REVS = 10
STEP_FRACTION = 0.25
STEP_MIN_M = 5e-6
STEADY = 0.01  # largest relative speed change between the two averages


def _revolutions(sig) -> list[tuple[int, int, float, float]]:
    """(first sample, end sample, start s, end s) of each revolution the samples cover whole."""
    idx = np.searchsorted(sig.t_s, sig.keyphasor_s)
    return [(int(a), int(b), float(ta), float(tb))
            for a, b, ta, tb in zip(idx[:-1], idx[1:], sig.keyphasor_s[:-1], sig.keyphasor_s[1:], strict=True)
            if 0 < a < b < len(sig.t_s)]


def _runs(flags: list[bool]) -> list[tuple[int, int]]:
    """[first, last] index of each run of True."""
    out, start = [], None
    for i, f in enumerate([*flags, False]):
        if f and start is None:
            start = i
        elif not f and start is not None:
            out.append((start, i - 1))
            start = None
    return out


def detect(sig) -> list[dict]:
    """The baseline's events for one recording, in the ``diagnose --json`` schema."""
    revs = _revolutions(sig)
    events: list[dict] = []
    rub_plane = next((p for p in sig.planes
                      if sig.nodes[sig.names.index(f"{p}_x")] == sig.design.rub.node), None)
    if rub_plane is not None and revs:
        x, y = sig.channel(f"{rub_plane}_x"), sig.channel(f"{rub_plane}_y")
        limit = RUB_FRACTION * sig.design.rub.clearance
        hot = [bool(np.nanmax(np.hypot(x[a:b], y[a:b])) >= limit) for a, b, _, _ in revs]
        for i, j in _runs(hot):
            if j - i + 1 >= RUB_REVS:  # decided at the end of the RUB_REVS-th revolution
                events.append({"condition": "rub", "probe": rub_plane, "onset_s": revs[i + RUB_REVS - 1][3],
                               "clear_s": revs[j][3]})
    for t0, t1 in zip(sig.keyphasor_s[:-1], sig.keyphasor_s[1:], strict=True):
        rpm = float(sig.speed_at(t0))
        if rpm > 0 and t1 - t0 > KP_LATE * 60.0 / rpm:
            events.append({"condition": "sensor_fault", "probe": "keyphasor",
                           "onset_s": t0 + KP_LATE * 60.0 / rpm, "clear_s": t1})
    if len(revs) >= 2 * STEP_REVS:
        # 1X vector per revolution and channel: the samples against the shaft phase, linear between pulses.
        ones = []
        for a, b, ta, tb in revs:
            phase = 2 * np.pi * (sig.t_s[a:b] - ta) / (tb - ta)
            ones.append(2 * np.nanmean(sig.data_m[:, a:b] * np.exp(-1j * phase), axis=1))
        ones = np.array(ones)
        last = -np.inf
        for k in range(STEP_REVS, len(revs) - STEP_REVS + 1, STEP_REVS):
            before, after = ones[k - STEP_REVS:k].mean(axis=0), ones[k:k + STEP_REVS].mean(axis=0)
            moved = np.abs(after - before)
            big = np.mean(moved > np.maximum(STEP_FRACTION * np.abs(before), STEP_MIN_M)) >= 0.5
            rpm0, rpm1 = (float(sig.speed_at(revs[i][2])) for i in (k - STEP_REVS, k + STEP_REVS - 1))
            steady = abs(rpm1 - rpm0) <= STEADY * max(rpm0, 1.0)
            if big and steady and k - last > STEP_REVS:
                t = revs[k + STEP_REVS - 1][3]  # decided once the second average is complete
                events.append({"condition": "unbalance_change", "probe": "machine", "onset_s": t,
                               "clear_s": t, "value": float(moved.max())})
                last = k
    return events


def main(argv: list[str]) -> int:
    from rotor_rig.scoring import score_detector

    if len(argv) != 1:
        print("usage: python examples/baseline_detector.py SCENARIO_DIR", file=sys.stderr)
        return 2
    res = score_detector(argv[0], detect)
    print(f"{'condition':18s} {'episodes':>8s} {'detected':>8s} {'false':>6s} {'recall':>7s} "
          f"{'precision':>9s}")

    def f(v):
        return "-" if v is None else f"{v:.3f}"

    for c, s in res["total"].items():
        print(f"{c:18s} {s.episodes:8d} {s.detected:8d} {s.alarms_false:6d} {f(s.recall):>7s} "
              f"{f(s.precision):>9s}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
