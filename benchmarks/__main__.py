"""Every benchmark, one after another: python -m benchmarks [NAME...] (default: all of them).

Each prints its table and verdicts and writes benchmarks/results/NAME.json;
see benchmarks/README.md for what each one measures.
"""

from __future__ import annotations

import importlib
import sys
import time

NAMES = ("physics_step_rate", "small_teams", "scale", "irsim_step_rate", "render_rate", "irsim_render",
         "batch_rate", "compare_workers", "range_sensor", "space_io", "vector_env", "live_view",
         "map_loading", "record_every", "batch_stages", "vmas_side_by_side", "chunks", "batch_reset")


def main(names: list[str]) -> None:
    unknown = sorted(set(names) - set(NAMES))
    if unknown:
        sys.exit(f"unknown benchmark {', '.join(unknown)}; expected some of {', '.join(NAMES)}")
    for name in names or NAMES:
        started = time.perf_counter()
        print(f"== {name}", flush=True)
        importlib.import_module(f"benchmarks.{name}").main()
        print(f"({time.perf_counter() - started:.0f} s)\n", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
