"""The native linear-blend-skinning kernel: ``lbs_kernel.cc``, compiled on
first use and called as an XLA:CPU custom call.

XLA:CPU turns the table look-ups of skinning into scalar loads (see
``benchmarks/bench_skin.py``); the kernel does sixteen vertices per vector
instruction with AVX-512 register permutes. :func:`toon3d.skin.linear_blend_skin`
uses it for float32 input on the CPU when it is available, and the pure-JAX
version otherwise; both compute the same sum (to float32 rounding), and
derivatives always come from the pure-JAX one.

It is built with the C++ compiler (``$CXX``, else ``c++``) for this machine's
CPU (``-march=native``), against the XLA FFI headers that ship with jaxlib,
into ``$TOON3D_CACHE`` (else ``~/.cache/toon3d``; if that cannot be written,
a private temporary folder), keyed by the source, the compiler, jaxlib and
the CPU, so it is compiled once per machine. Where it
cannot be (no compiler, no AVX-512, an unwritable cache),
:func:`available` is False and :func:`status` says why. ``TOON3D_NATIVE=0``
turns it off.
"""

from __future__ import annotations

import ctypes
import functools
import hashlib
import os
import platform
import shutil
import stat
import subprocess
import tempfile
from pathlib import Path

SOURCE = Path(__file__).with_name("lbs_kernel.cc")
TARGET = "toon3d_linear_blend_skin"
MAX_INFLUENCES = 16          # the kernel's limit on K
_FLAGS = ["-O3", "-march=native", "-std=c++17", "-shared", "-fPIC", "-w"]


def cache_dir() -> Path:
    return Path(os.environ.get("TOON3D_CACHE") or Path.home() / ".cache" / "toon3d")


def _private_temp_dir() -> Path:
    """``$TMPDIR/toon3d-cache-<uid>``, refused unless this user owns it and
    nobody else can write to it (a shared /tmp must not hand us a library)."""
    folder = Path(tempfile.gettempdir()) / f"toon3d-cache-{os.getuid()}"
    folder.mkdir(mode=0o700, exist_ok=True)
    st = folder.lstat()
    if not stat.S_ISDIR(st.st_mode) or st.st_uid != os.getuid() or st.st_mode & 0o022:
        raise PermissionError(f"{folder} is not a private folder of this user")
    return folder


def _cpu_signature() -> str:
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return platform.processor()
    lines = [ln for ln in text.splitlines() if ln.startswith(("model name", "flags"))]
    return "\n".join(sorted(set(lines)))


def _compiler_version(cxx: str) -> str:
    return subprocess.run([cxx, "--version"], capture_output=True, text=True,
                          timeout=60).stdout


def _library_name(cxx: str) -> str:
    """The built library's file name: a hash of everything that goes into it."""
    import jaxlib

    key = hashlib.sha256()
    for part in (SOURCE.read_bytes(), _compiler_version(cxx).encode(), jaxlib.__version__.encode(),
                 " ".join(_FLAGS).encode(), _cpu_signature().encode()):
        key.update(part)
        key.update(b"\0")
    return f"lbs_kernel-{key.hexdigest()[:16]}.so"


def _built(out: Path, cxx: str) -> Path:
    """``out``, compiled first if it is not there: to a temporary file beside
    it, then renamed (several processes may build at once; each sees a whole
    library or none)."""
    if out.exists():
        return out
    import jax

    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(suffix=".so", dir=out.parent)
    os.close(fd)
    try:
        done = subprocess.run([cxx, *_FLAGS, "-I", jax.ffi.include_dir(), str(SOURCE), "-o", tmp],
                              capture_output=True, text=True, timeout=600)
        if done.returncode:
            raise RuntimeError(f"{cxx} failed:\n{done.stderr.strip()[-2000:]}")
        os.replace(tmp, out)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return out


@functools.cache
def _load() -> tuple[bool, str]:
    """Build (if needed), load and register the kernel: ``(ok, status)``."""
    if os.environ.get("TOON3D_NATIVE", "1") == "0":
        return False, "turned off (TOON3D_NATIVE=0)"
    if platform.machine() not in ("x86_64", "AMD64"):
        return False, f"the kernel is written for x86-64 with AVX-512; this is {platform.machine()}"
    if "avx512f" not in _cpu_signature():
        return False, "this CPU has no AVX-512F"
    cxx = os.environ.get("CXX") or "c++"
    if shutil.which(cxx) is None:
        return False, f"no C++ compiler ({cxx!r} not found)"
    import jax

    try:
        name = _library_name(cxx)
        try:
            lib_path = _built(cache_dir() / name, cxx)
        except OSError:
            # An unwritable cache (a read-only home on some JupyterHubs):
            # a temporary folder that only this user can write.
            lib_path = _built(_private_temp_dir() / name, cxx)
        lib = ctypes.cdll.LoadLibrary(str(lib_path))
        jax.ffi.register_ffi_target(TARGET, jax.ffi.pycapsule(lib.Toon3dLinearBlendSkin),
                                    platform="cpu")
    except (OSError, RuntimeError, subprocess.TimeoutExpired) as e:
        return False, f"could not build or load {SOURCE.name}: {e}"
    return True, f"in use: {lib_path}"


def available() -> bool:
    """Whether the native kernel is built, loaded and registered."""
    return _load()[0]


def status() -> str:
    """Why the kernel is or is not in use."""
    return _load()[1]


def skin(points, joints, weights, skin_matrices):
    """The kernel: float32 ``(V, 3)``, int32 ``(V, K)``, float32 ``(V, K)``,
    float32 ``(J, 4, 4)`` -> float32 ``(V, 3)``; indices masked to the
    power-of-two table as in :func:`toon3d.skin.linear_blend_skin`. No
    derivatives (that function supplies them); ``jax.vmap`` runs it once
    per batch element."""
    import jax

    if not available():
        raise RuntimeError(f"toon3d's native skinning kernel is not available: {status()}")
    call = jax.ffi.ffi_call(TARGET, jax.ShapeDtypeStruct(points.shape, points.dtype),
                            vmap_method="expand_dims")
    return call(points, joints, weights, skin_matrices)
