"""Run every benchmark in this folder, one after the other (``make bench``).

Each ``bench_*.py`` prints its own table of ratios against the baseline its issue names; they are
measurements, not tests, and take a few minutes in all on two cores.
"""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

here = Path(__file__).resolve().parent
failed = []
for script in sorted(here.glob("bench_*.py")):
    print(f"\n=== {script.name} ===", flush=True)
    if subprocess.run([sys.executable, str(script)], cwd=here.parent).returncode != 0:
        failed.append(script.name)
if failed:
    sys.exit(f"benchmarks failed: {', '.join(failed)}")
