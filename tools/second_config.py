"""Print the environment of the suite's second numerics run: another BLAS kernel and numpy's baseline SIMD.

``make test`` runs the numerics-sensitive tests a second time under this configuration, so that a
tolerance tuned to one instruction set fails on the developer's machine rather than on a user's:

- ``OPENBLAS_CORETYPE``: an OpenBLAS kernel family other than the one OpenBLAS picks on this CPU
  (Sandybridge: AVX without FMA; Nehalem, SSE only, when the native kernel already is Sandybridge);
- ``NPY_DISABLE_CPU_FEATURES``: every optional SIMD path numpy dispatches to on this CPU, so its
  ufuncs and sorts run their baseline code.

Usage: ``env $(python tools/second_config.py) python -m pytest ...``; the chosen configuration is also
written to stderr.  ``--check`` instead verifies, in a process started under that environment, that it
took effect (exit 1 otherwise).
"""

from __future__ import annotations

import os
import sys

import numpy as np
from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__
from threadpoolctl import threadpool_info

#: kernel families tried in turn; the first one that is not the native kernel is used
ALTERNATIVE_KERNELS = ("Sandybridge", "Nehalem")


def _openblas_kernels() -> list[str]:
    np.ones((2, 2)) @ np.ones((2, 2))  # load numpy's BLAS
    import scipy.linalg  # noqa: F401  scipy ships its own OpenBLAS: it must follow the same variable

    return [i.get("architecture", "") for i in threadpool_info() if i.get("internal_api") == "openblas"]


def main(argv: list[str]) -> int:
    if "--check" in argv:
        want = os.environ.get("OPENBLAS_CORETYPE", "")
        kernels = _openblas_kernels()
        simd = [f for f in __cpu_dispatch__ if __cpu_features__.get(f)]
        ok = bool(want) and kernels and all(k.lower() == want.lower() for k in kernels) and not simd
        print(
            f"second configuration: OpenBLAS kernels {kernels} (asked {want!r}), numpy SIMD still on: {simd}",
            file=sys.stderr,
        )
        return 0 if ok else 1
    native = _openblas_kernels()
    kernel = next(k for k in ALTERNATIVE_KERNELS if all(n.lower() != k.lower() for n in native))
    simd = " ".join(f for f in __cpu_dispatch__ if __cpu_features__.get(f))
    print(
        f"second configuration: OpenBLAS {kernel} instead of {', '.join(native) or 'none'}; "
        f"numpy without {simd or 'no optional SIMD'}",
        file=sys.stderr,
    )
    print(f"OPENBLAS_CORETYPE={kernel}" + (f" NPY_DISABLE_CPU_FEATURES={simd.replace(' ', ',')}" if simd else ""))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
