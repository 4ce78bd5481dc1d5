"""`make fuzz`: run the property tests under the `fuzz` profile in rounds until FUZZ_SECONDS pass.

Each round (FUZZ_EXAMPLES per property test, default 500: about 30 s here) uses a new hypothesis
seed; the examples tried are summed from hypothesis's statistics and reported at the end; a
round that has begun is finished, so the run can overrun FUZZ_SECONDS by up to one round.
Exits 1 as soon as a round finds a failure.
"""
from __future__ import annotations

import os
import re
import subprocess
import sys
import time


def main() -> int:
    """Fuzz for FUZZ_SECONDS (default 300) and print the number of examples tried."""
    budget = float(os.environ.get("FUZZ_SECONDS", "300"))
    env = dict(os.environ, HYPOTHESIS_PROFILE="fuzz", FUZZ_EXAMPLES=os.environ.get("FUZZ_EXAMPLES", "500"))
    start = time.monotonic()
    tried, rounds, seed = 0, 0, int(os.environ.get("FUZZ_SEED", time.time_ns() % 1_000_000))
    while time.monotonic() - start < budget:
        r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "tests/property",
                            "--hypothesis-show-statistics", f"--hypothesis-seed={seed + rounds}"],
                           env=env, capture_output=True, text=True)
        n = sum(int(m) for m in re.findall(r"(\d+) passing\b", r.stdout))
        tried += n
        rounds += 1
        print(f"fuzz round {rounds} (seed {seed + rounds - 1}): {n:,} examples, {tried:,} in "
              f"{time.monotonic() - start:.0f} s", flush=True)
        if r.returncode != 0:
            print(r.stdout[-6000:])
            print(f"FUZZ FAILED after {tried:,} examples", flush=True)
            return 1
    print(f"fuzz: {tried:,} examples in {rounds} rounds, {time.monotonic() - start:.0f} s, no failure")
    return 0


if __name__ == "__main__":
    sys.exit(main())
