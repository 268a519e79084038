"""Reproducible numerics: one scenario records the same numbers on every host inside the envelope
stated at the end.

Measured 2026-12-25 on one AMD EPYC host, forcing each choice in turn (six shipped scenarios,
10 s in process, the recorded states, commands and broadcasts hashed). The numbers depended on
two choices that the libraries make for the CPU they load on:
- OpenBLAS's kernel, picked at load for the CPU unless OPENBLAS_CORETYPE names one. This host
  exports OPENBLAS_CORETYPE=Haswell. The default scenario's reference digests, recorded on the
  host before, match the SkylakeX kernels only. 3-vector dot products, `np.linalg.norm` and
  `R.T @ v` differ between kernels in the last bit, and every scenario's recording changed
  between some two of Nehalem, Sandybridge, Haswell, Zen and SkylakeX.
- numpy's SIMD level for its vector loops (x86-64-v2, v3, v4). Three scenarios changed.

So every interpreter of the project's venv pins both before numpy loads. A `.pth` file that
scripts/install.sh writes (`pth_line`) does this, and `site` runs it at interpreter start, ahead
of any import. The pins are OpenBLAS's Nehalem kernels and numpy's baseline loops. Both are
x86-64-v2 code, which numpy 2.4 requires of every host anyway, so every host that runs numpy runs
them the same way. They override what the environment says (this host's Haswell among it).
`UAVSWARM_HOST_NUMERICS=1` leaves the environment alone, for whoever wants the host's own kernels
back and gives up the reproducibility with them.

Not pinned: glibc's libm picks FMA or SSE2 variants of sin, exp, atan2, ... by the CPU, and that
choice too changed the numbers (measured with `GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA,-AVX512F`).
The loader reads that tunable before any Python runs, so a process cannot set it for itself. The
envelope of the claim is therefore: x86-64 hosts with FMA and AVX2 (x86-64-v3: Intel since
Haswell, 2013; AMD since Excavator, 2015) and the same glibc (2.36, Debian 12) and wheels
(requirements.lock).
"""
from __future__ import annotations

import ctypes
import glob
import os

PINNED = {"OPENBLAS_CORETYPE": "Nehalem", "NPY_DISABLE_CPU_FEATURES": "X86_V3 X86_V4 AVX512_ICL"}
"""Environment variable -> value set before numpy loads (numpy 2.4's names for the SIMD targets
above its x86-64-v2 baseline)."""

PTH_FILE = "uavswarm_numerics.pth"
"""The file scripts/install.sh writes into the venv's site-packages."""


OPT_OUT = "UAVSWARM_HOST_NUMERICS"
"""Set to 1 to leave the environment's OpenBLAS and numpy choices alone."""


def pth_line() -> str:
    """The `.pth` file's one line. `site` executes lines that begin with `import` at every
    interpreter start, so it sets the pins before anything can import numpy."""
    return f"import os; os.environ.get({OPT_OUT!r}) == '1' or os.environ.update({PINNED!r})\n"


def openblas_core() -> str:
    """The kernel numpy's OpenBLAS runs in this process ("unknown" when it cannot be asked)."""
    import numpy

    libraries = glob.glob(os.path.join(os.path.dirname(numpy.__file__), os.pardir, "numpy.libs", "*openblas*"))
    for library in libraries:
        openblas = ctypes.CDLL(library)
        for symbol in ("scipy_openblas_get_corename64_", "openblas_get_corename64_", "openblas_get_corename"):
            corename = getattr(openblas, symbol, None)
            if corename is not None:
                corename.restype = ctypes.c_char_p
                return corename().decode()
    return "unknown"


def numpy_simd_targets() -> list[str]:
    """The SIMD targets above the baseline that numpy dispatches to in this process."""
    from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__

    return [target for target in __cpu_dispatch__ if __cpu_features__.get(target)]


def in_effect() -> str:
    """What this process computes with, for a run's metadata: e.g. "OpenBLAS Nehalem, numpy SIMD baseline"."""
    targets = numpy_simd_targets()
    return f"OpenBLAS {openblas_core()}, numpy SIMD {' '.join(targets) if targets else 'baseline'}"
