"""Test-session settings.

One BLAS thread: the suite's matrices are small to medium, where OpenBLAS threads on a loaded
2-core machine cost far more than they give (measured: a 176 x 176 eigh 3 ms single-threaded,
0.4 s with two threads under load). Set before numpy is imported by any test module.
"""

import os
import sys
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

sys.path.insert(0, str(Path(__file__).parent))  # tests/toy.py
