"""Run every benchmark in this folder, one after the other.

    .venv/bin/python bench/run_all.py

Each benchmark prints its timings and the ratios against a baseline measured in the
same run (no time is asserted anywhere: these machines are shared and noisy).
"""

import subprocess
import sys
from pathlib import Path

here = Path(__file__).parent
code = 0
for script in sorted(here.glob("bench_*.py")):
    print(f"=== {script.name}", flush=True)
    code |= subprocess.call([sys.executable, str(script)])
sys.exit(code)
