"""The command line's entry point (``hybridlang``, ``python -m hybridlang``): one BLAS thread
before numpy loads, then ``cli.main``.

numpy's BLAS (OpenBLAS in its wheels) starts a thread per core for every matrix product, and
the products hybridlang makes are small: an ensemble's stage sums (12 stages by a few thousand
runs), the checker's Lohner and QR matrices. There the extra threads only spin between products,
which doubled the user CPU of an ensemble on two cores (bench/findings.md) without a faster
result, and changed no bit of it. A user's own setting of ``OPENBLAS_NUM_THREADS``,
``OMP_NUM_THREADS`` or ``MKL_NUM_THREADS`` is kept; the Python API (``import hybridlang``) sets
nothing, since numpy may be loaded already and is the caller's to configure.
"""

from __future__ import annotations

import os

BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def main() -> None:
    for name in BLAS_THREADS:
        os.environ.setdefault(name, "1")
    from .cli import main as cli_main  # (after the environment: cli imports numpy)

    cli_main()
