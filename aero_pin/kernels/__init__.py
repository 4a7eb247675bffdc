"""Compiled kernels: the one implementation of each hot law, observer and integrator.

Every kernel here is a numba ``njit`` function compiled with ``cache=True`` (the machine code
is kept beside the module in ``__pycache__``; a cold start compiles once, docs/design.md 4.11)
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
  controller's state, the observer's constants), which also define the layout.

Importing :mod:`aero_pin` does not import numba; the kernels load with the simulation. The
threading layer is numba's work queue unless ``NUMBA_THREADING_LAYER`` says otherwise.
"""

import os

import numba

if "NUMBA_THREADING_LAYER" not in os.environ:
    # The built-in work queue: it survives a fork (GNU OpenMP, which numba would otherwise
    # pick where it is installed, aborts a forked child such as a process-pool worker). It
    # is not safe for concurrent calls from several threads, so the toolkit runs parallel
    # kernels from the main thread only (:mod:`aero_pin.sim.compiled`).
    numba.config.THREADING_LAYER = "workqueue"
