"""SHA-256 for compiled code: OpenSSL's libcrypto called from numba (:func:`sha256_into`).

Why: MAVLink signing of the plant link hashes every frame sent and received, on the lockstep's
critical path. Hashing in Python (hashlib copy/update/digest plus the frame slicing around it)
cost ~20 us per frame exchange; called from compiled code, the codec signs or checks a whole
datagram in the same call that frames or scans it. This uses the libcrypto that CPython's
``_hashlib`` already loaded, through its low-level ``SHA256_Init`` / ``SHA256_Update`` /
``SHA256_Final`` with the context in a caller's uint8 array: 0.17 us per 120-byte hash. The
one-shot ``SHA256()`` costs 0.86 us (OpenSSL 3 fetches the algorithm on each call), so it is
not used. numba's cache keeps working: the symbols are resolved by name when a cached
function is loaded, after this module has loaded the library.
"""

from __future__ import annotations

import _hashlib  # noqa: F401  (loads libcrypto into the process)
import ctypes
import ctypes.util
from typing import Any

import llvmlite.binding as llvm
import numpy as np
from numba import njit, types
from numpy.typing import NDArray

CTX_BYTES = 128
"""Room for an OpenSSL SHA256_CTX (112 bytes)."""
DIGEST_BYTES = 32


def _libcrypto_path() -> str:
    """The libcrypto this process has loaded (for ``_hashlib``), else the system's."""
    try:
        with open("/proc/self/maps") as f:
            paths = [line.split()[-1] for line in f if "libcrypto" in line]
    except OSError:
        paths = []
    path = paths[0] if paths else ctypes.util.find_library("crypto")
    if path is None:
        raise ImportError("seaskim._sha256: libcrypto (OpenSSL) not found")
    try:
        lib = ctypes.CDLL(path)
        for name in ("SHA256_Init", "SHA256_Update", "SHA256_Final"):
            getattr(lib, name)
    except (OSError, AttributeError) as e:
        raise ImportError(f"seaskim._sha256: {path} lacks the SHA256_* functions: {e}") from e
    return path


llvm.load_library_permanently(_libcrypto_path())
# typed Any: to mypy, calling an ExternalFunction builds a numba signature
_init: Any = types.ExternalFunction("SHA256_Init", types.intc(types.voidptr))
_update: Any = types.ExternalFunction("SHA256_Update",
                                      types.intc(types.voidptr, types.voidptr, types.uintp))
_final: Any = types.ExternalFunction("SHA256_Final", types.intc(types.voidptr, types.voidptr))


@njit(cache=True)
def sha256_into(data: NDArray[np.uint8], n: int, out: NDArray[np.uint8],
                ctx: NDArray[np.uint8]) -> None:
    """SHA-256 of ``data[:n]`` into ``out[:32]``; ``ctx`` is CTX_BYTES bytes of scratch."""
    if not (0 <= n <= data.shape[0] and out.shape[0] >= DIGEST_BYTES
            and ctx.shape[0] >= CTX_BYTES):
        raise ValueError("sha256_into: buffer too small")
    _init(ctx.ctypes.data)
    _update(ctx.ctypes.data, data.ctypes.data, n)
    _final(out.ctypes.data, ctx.ctypes.data)
