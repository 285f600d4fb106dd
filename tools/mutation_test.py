"""The test command cosmic-ray runs for one mutant (see tools/mutation.py).

``python tools/mutation_test.py MODULE TEST_FILE...``: gives the run a fresh numba cache copied
from the one built from the unmutated tree, less the entries of MODULE and of the modules that
compile MODULE's functions (``CANAV_MUTATION_CACHE``, ``CANAV_MUTATION_STALE``, set by
tools/mutation.py), then runs ``pytest -x`` on the test files without doctests.
Exit status 0 means the mutant survived.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path


def main() -> int:
    module, tests = sys.argv[1], sys.argv[2:]
    # both set by tools/mutation.py, so that this script imports nothing of the tool (an edit of
    # the tool during a session cannot break the test command and count mutants as killed)
    stale = set(os.environ["CANAV_MUTATION_STALE"].split(","))
    base = Path(os.environ["CANAV_MUTATION_CACHE"])
    with tempfile.TemporaryDirectory(prefix="canav-mut-") as tmp:
        cache = Path(tmp) / "numba"
        if base.exists():
            shutil.copytree(base, cache)
            for f in cache.rglob("*.nb[ic]"):
                if f.name.split(".")[0] in stale:
                    f.unlink()
        env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
        tests = [t for t in tests if Path(t.split("::")[0]).exists()]
        cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider",
               "-o", "addopts=", "--timeout=100", "--timeout-method=thread", *tests]
        return subprocess.run(cmd, env=env, stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL).returncode


if __name__ == "__main__":
    sys.exit(main())
