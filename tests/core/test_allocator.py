"""keep_freed_memory: arrays freed and made again come from kept memory, with no page faults."""

from __future__ import annotations

import subprocess
import sys

ROUNDS = 100
# three 3.2 MB arrays made and freed per round, after five rounds of warm-up; prints the minor page faults
SCRIPT = f'''
import resource, sys
import numpy as np
from jointdep_core.allocator import keep_freed_memory
if sys.argv[1] == 'keep':
    assert keep_freed_memory()
def work():
    a = np.ones(400_000)
    b = a * 2.0
    return float((a + b)[0])
for _ in range(5):
    work()
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range({ROUNDS}):
    work()
print(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
'''


def _page_faults(mode: str) -> int:
    run = subprocess.run([sys.executable, '-c', SCRIPT, mode], capture_output=True, text=True, check=True)
    return int(run.stdout)


def test_kept_memory_is_reused_without_page_faults() -> None:
    pages = 3 * 400_000 * 8 // 4096
    assert _page_faults('plain') > ROUNDS * pages // 2, 'glibc returned nothing to the kernel: the test shows nothing'
    assert _page_faults('keep') < ROUNDS

