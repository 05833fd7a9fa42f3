"""``python -m bench [solver|faults|sweep|rig|dataset|diagnostics|view|soak] [flags]``: run the benchmarks,
print figures.

Without a name all but the soak run (it takes an hour by default), the solver's first; flags such as
``--quick`` and ``--json`` go to each.
"""

from __future__ import annotations

import sys

from . import (
    dataset_throughput,
    diagnostics,
    fault_cost,
    rig_realtime,
    soak,
    solver_rtf,
    sweep_speed,
    view_convert,
)

BENCHMARKS = {"solver": solver_rtf.main, "faults": fault_cost.main, "sweep": sweep_speed.main,
              "rig": rig_realtime.main, "dataset": dataset_throughput.main, "diagnostics": diagnostics.main,
              "view": view_convert.main, "soak": soak.main}
NOT_BY_DEFAULT = ("soak",)


def main(argv: list[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    if args and args[0] in BENCHMARKS:
        return BENCHMARKS[args[0]](args[1:])
    code = 0
    for name, bench in BENCHMARKS.items():
        if name in NOT_BY_DEFAULT:
            continue
        print(f"== {name} ==", flush=True)
        code = bench(args) or code
    return code


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
