"""Compiled kernels: the one implementation of each hot law, observer and integrator.

Every kernel here is a numba ``njit`` function compiled with ``cache=True`` (a cold start
compiles once, later processes load the machine code; docs/design.md 4.11)
and **without** ``fastmath``: each floating-point operation is the one written, in the order
written, so a kernel gives the same bits as the numpy expression it replaced when numpy's
own vector maths (AVX-512) is switched off (``NPY_DISABLE_CPU_FEATURES``), and agrees to
rounding otherwise. The numpy versions live on as test oracles in ``tests/oracles``.

Conventions:

* a *row* kernel works on one batch member: 1-D arrays of the six channels (x, y, z, phi,
  theta, psi) and small 2-D blocks, written in place;
* a batch wrapper runs a row kernel over the leading axis of ``(N, 6)`` arrays, so a batch
  member's numbers never depend on the others (a batch equals its members bit for bit);
* parameters are packed in float64 arrays by the Python classes that own them (the
  controller's state, the observer's constants), which also define the layout;
* the machine code is cached in :func:`kernel_cache_dir`, one folder per version of the
  kernel sources (``NUMBA_CACHE_DIR`` overrides it).

Importing :mod:`aero_pin` does not import numba; the kernels load with the simulation. The
threading layer is numba's work queue unless ``NUMBA_THREADING_LAYER`` says otherwise.
"""

import hashlib
import os
from pathlib import Path

import numba

# The reference path uses the C library's scalar maths, never Intel's vector library (SVML,
# used by numba whenever it is installed): its results differ in the last bits.
# (numba.config defines its options through globals() at import, which its type hints do not
# declare: hence the three targeted ignores in this module.)
numba.config.DISABLE_INTEL_SVML = True  # type: ignore[attr-defined]

if "NUMBA_THREADING_LAYER" not in os.environ:
    # The built-in work queue: it survives a fork (GNU OpenMP, which numba would otherwise
    # pick where it is installed, aborts a forked child such as a process-pool worker). It
    # is not safe for concurrent calls from several threads, so the toolkit runs parallel
    # kernels from the main thread only (:mod:`aero_pin.sim.compiled`).
    numba.config.THREADING_LAYER = "workqueue"  # type: ignore[attr-defined]


def kernel_cache_dir() -> Path:
    """Where the compiled kernels are cached: one folder per version of this package's
    sources (``$XDG_CACHE_HOME/aero_pin/numba/<hash>``, by default under ``~/.cache``).

    numba checks a cached function against its own file only, so a kernel that calls a
    kernel of another module would otherwise keep stale machine code after that module
    changed; keying the folder on every kernel source rules that out.
    """
    digest = hashlib.sha256()
    for path in sorted(Path(__file__).parent.glob("*.py")):
        digest.update(path.name.encode() + b"\0" + path.read_bytes())
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "aero_pin" / "numba" / digest.hexdigest()[:16]


if "NUMBA_CACHE_DIR" not in os.environ:
    try:
        _folder = kernel_cache_dir()
        _folder.mkdir(parents=True, exist_ok=True)
    except (OSError, RuntimeError):  # no (writable) home: numba's default places
        pass
    else:
        numba.config.CACHE_DIR = str(_folder)  # type: ignore[attr-defined]
