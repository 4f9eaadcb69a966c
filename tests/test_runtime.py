from __future__ import annotations

import json
import subprocess
import sys

import pytest

from daf.cli import main
from daf.runtime import tune_malloc_from_env

# Allocates 20 blocks of 3 MB (about what one plan position allocates for N = 1000), frees
# them, and counts the page faults of 20 such rounds after a warm-up round.
FAULTS = """
import json, resource, sys
from daf.runtime import tune_malloc
tuned = sys.argv[1] == "tuned" and tune_malloc()
import numpy as np
def round_():
    blocks = [np.ones(3 << 18, dtype=np.float32) for _ in range(20)]
    return sum(float(b[-1]) for b in blocks)
round_()
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(20):
    round_()
print(json.dumps({"tuned": tuned,
                  "faults": resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before}))
"""


def _faults(mode: str) -> dict[str, object]:
    out = subprocess.run([sys.executable, "-c", FAULTS, mode], capture_output=True, text=True,
                         check=True)
    return json.loads(out.stdout)  # type: ignore[no-any-return]


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc malloc only")
def test_tuned_malloc_reuses_freed_blocks_instead_of_faulting_them_in_again() -> None:
    default, tuned = _faults("default"), _faults("tuned")
    if not tuned["tuned"]:
        pytest.skip("this libc has no mallopt")
    # 20 rounds of 60 MB are 20 * 15360 pages: the default allocator returns them to the
    # kernel after every round, the tuned one keeps them
    assert int(default["faults"]) > 100_000  # type: ignore[call-overload]
    assert int(tuned["faults"]) < 0.01 * int(default["faults"])  # type: ignore[call-overload]


def test_daf_malloc_default_leaves_malloc_alone(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("DAF_MALLOC", "default")
    assert tune_malloc_from_env() is False


def test_bad_daf_malloc_is_a_one_line_error(monkeypatch: pytest.MonkeyPatch,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setenv("DAF_MALLOC", "jemalloc")
    assert main(["rollout", "--episodes", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["daf rollout: error: DAF_MALLOC must be one of tuned, default, got 'jemalloc'"]
