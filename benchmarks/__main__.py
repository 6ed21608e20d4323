"""``python -m benchmarks`` (``make bench``): run every ``benchmarks/bench_*.py``
module's ``main()``, in name order. ``python -m benchmarks bench_grade`` runs one."""

import importlib
import sys
from pathlib import Path

if __name__ == "__main__":
    names = sys.argv[1:]
    for path in sorted(Path(__file__).parent.glob("bench_*.py")):
        if not names or path.stem in names:
            print(f"== {path.stem}", flush=True)
            importlib.import_module(f"benchmarks.{path.stem}").main()
