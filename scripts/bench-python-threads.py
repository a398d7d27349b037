"""Two simulations in two Python threads against the same two one after the other.

    .venv/bin/python scripts/bench-python-threads.py [REPEATS]     (default 5)

The scenario is scenarios/peer_basilisk.toml with a hundred times its duration (360000 s of the
closed loop at 0.1 s), recording every 100th sample. `lyra.run` releases the GIL while it simulates, so on two cores the
threaded pair should take about half as long. The two ways alternate, REPEATS times; the
script prints each time, the medians and their ratio.
"""

import pathlib
import statistics
import sys
import threading
import time

import lyra

ROOT = pathlib.Path(__file__).resolve().parents[1]
# A hundred times as long, recording every 100th sample: the loop's cost, not the recording's page
# faults (which two threads of one process take in turn).
TEXT = (ROOT / "scenarios" / "peer_basilisk.toml").read_text().replace("duration = 3600.0\n", "duration = 360000.0\n").replace("[output]\nevery = 10\n", "[output]\nevery = 100\n")


def one():
    lyra.run(TEXT, base_dir=ROOT / "scenarios")


def apart():
    started = time.perf_counter()
    one()
    one()
    return time.perf_counter() - started


def together():
    threads = [threading.Thread(target=one) for _ in range(2)]
    started = time.perf_counter()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return time.perf_counter() - started


def main():
    assert "duration = 360000.0" in TEXT and "every = 100" in TEXT
    repeats = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    one()  # warm the page cache and the allocator
    a, t = [], []
    for _ in range(repeats):
        a.append(apart())
        t.append(together())
    print("one after the other, s:", " ".join(f"{x:.3f}" for x in a))
    print("two threads, s:        ", " ".join(f"{x:.3f}" for x in t))
    ma, mt = statistics.median(a), statistics.median(t)
    print(f"medians: {ma:.3f} s apart, {mt:.3f} s in two threads: {ma / mt:.2f}x")


if __name__ == "__main__":
    main()
