"""The CPU kernels the numerics run on: held to AVX2 by default, so a run gives the same bytes on
any x86-64 CPU with AVX2.

torch (ATen's vectorised kernels, oneDNN's convolutions, MKL's BLAS), OpenCV and numpy each pick
their float kernels by the CPU's vector instructions when they are loaded. AVX-512 and AVX2
kernels round differently, and a training amplifies the difference to a change of seed's worth,
so without a pin an AVX-512 laptop and an AVX2 one train different models from the same code.
:func:`pin` caps each library at AVX2 through the environment variables it reads at load time,
before any of them is loaded (``import dipe`` calls it; variables already set are left as they
are). AVX2 is on nearly every x86-64 CPU of the last decade; on an AVX2 machine the pin costs
nothing, on an AVX-512 one a training takes 1.2 to 1.7x as long (docs/performance.md).

``DIPE_KERNELS=native`` turns the pin off: the libraries take the machine's fastest kernels, and
a run's digits are then the machine's own (:func:`notice` says so when a run starts). Depends on
nothing of the project; imports neither torch, numpy nor OpenCV itself.
"""

from __future__ import annotations

import os
import platform
import sys
from pathlib import Path
from typing import Mapping, MutableMapping

__all__ = ["SWITCH", "PINNED", "NATIVE", "pin_environment", "pin", "requested", "late_libraries",
           "torch_capability", "identity", "notice", "machine"]

SWITCH = "DIPE_KERNELS"
"""The environment variable that chooses the kernels: ``avx2`` (the default) or ``native``."""
PINNED, NATIVE = "avx2", "native"

# What each library reads, and the value that caps it at AVX2 (with FMA3 and F16C, the x86-64-v3
# level). OpenCV's and numpy's lists name every dispatch target beyond it that their builds have.
_TORCH = {
    "ATEN_CPU_CAPABILITY": "avx2",  # ATen's vectorised kernels (torch.backends.cpu.get_cpu_capability)
    "ONEDNN_MAX_CPU_ISA": "AVX2",   # oneDNN (convolutions, the fused Adam's vector code)
    "MKL_CBWR": "AVX2",             # MKL's code path (BLAS): the same one on Intel and AMD
}
_NUMPY = {"NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR"}
# OpenCV warns on stderr about each disabled feature the CPU lacks, so only those it has are named
_OPENCV_FEATURES = {  # OpenCV's name -> the /proc/cpuinfo flag that has it
    "AVX_VNNI": "avx_vnni", "AVX512F": "avx512f", "AVX512-COMMON": "avx512cd",
    "AVX512-SKX": "avx512bw", "AVX512-CLX": "avx512_vnni", "AVX512-CNL": "avx512ifma",
    "AVX512-ICL": "avx512_vbmi2",
}
_LIBRARIES = {"torch": _TORCH, "numpy": _NUMPY, "cv2": {"OPENCV_CPU_DISABLE": ""}}

_late: tuple[str, ...] = ()


def _cpu_flags() -> set[str] | None:
    """The CPU's feature flags from ``/proc/cpuinfo`` (None where it cannot be read)."""
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return None
    for line in text.splitlines():
        if line.startswith("flags"):
            return set(line.split(":", 1)[1].split())
    return None


def _is_x86() -> bool:
    return platform.machine().lower() in ("x86_64", "amd64")


def requested(environ: Mapping[str, str] = os.environ) -> str:
    """``avx2`` or ``native``, from :data:`SWITCH` (unset: ``avx2``); any other value is an error
    that names the variable."""
    value = environ.get(SWITCH, PINNED).strip().lower() or PINNED
    if value not in (PINNED, NATIVE):
        raise ValueError(f"{SWITCH}={environ.get(SWITCH)!r}: expected {PINNED!r} (the default: the "
                         f"same digits on any AVX2 CPU) or {NATIVE!r} (this machine's fastest kernels)")
    return value


def pin_environment(flags: set[str] | None = None) -> dict[str, str]:
    """The environment variables that cap torch, numpy and OpenCV at AVX2 on this CPU (``flags``:
    its feature flags, read from ``/proc/cpuinfo`` when None; empty off x86-64)."""
    if not _is_x86():
        return {}
    flags = _cpu_flags() if flags is None else flags
    features = [name for name, flag in _OPENCV_FEATURES.items() if flags is None or flag in flags]
    env = {**_TORCH, **_NUMPY}
    if features:
        env["OPENCV_CPU_DISABLE"] = ",".join(features)
    return env


def pin(environ: MutableMapping[str, str] = os.environ) -> dict[str, str]:
    """Set :func:`pin_environment`'s variables in ``environ`` where they are unset, unless
    :data:`SWITCH` says ``native``; returns those it set. Notes which of torch, numpy and OpenCV
    were loaded before (their kernels are then already chosen: :func:`late_libraries`)."""
    global _late
    if requested(environ) == NATIVE:
        return {}
    wanted = pin_environment()
    added = {k: v for k, v in wanted.items() if k not in environ}
    environ.update(added)
    _late = tuple(lib for lib, variables in _LIBRARIES.items()
                  if lib in sys.modules and any(k in added for k in variables))
    return added


def late_libraries() -> tuple[str, ...]:
    """The libraries that were loaded before :func:`pin` set their variables (unpinned)."""
    return _late


def torch_capability() -> str:
    """torch's CPU capability in use (``AVX2``, ``AVX512``, ``DEFAULT``, ...); imports torch."""
    import torch

    return str(torch.backends.cpu.get_cpu_capability())


def identity() -> str | None:
    """None when the numerics run on the pinned AVX2 kernels (the same on every such machine),
    else ``native:<torch's capability>``: what, besides code and data, decides a run's digits."""
    if requested() == PINNED and torch_capability() == "AVX2" and "torch" not in late_libraries():
        return None
    return f"{NATIVE}:{torch_capability()}"


def notice() -> str | None:
    """One line for the start of a run when its digits will be this machine's own (the pin is off,
    came too late, or the CPU has no AVX2); None when the kernels are pinned."""
    capability = torch_capability()
    if requested() == NATIVE:
        return (f"dipe: CPU kernels not pinned ({SWITCH}=native): torch runs its {capability} "
                f"kernels, so trained numbers are this machine's own, not the committed ones")
    if late_libraries():
        return (f"dipe: {', '.join(late_libraries())} loaded before dipe, so their CPU kernels are "
                f"not pinned to AVX2: import dipe first (trained numbers are this machine's own)")
    if capability != "AVX2":
        return (f"dipe: this CPU runs torch's {capability} kernels, not AVX2: trained numbers are "
                f"this machine's own, not the committed ones")
    return None


def machine() -> dict[str, object]:
    """The machine and kernels a result was made with: CPU model, logical CPUs, torch's version,
    CPU capability and threads, the kernel setting."""
    import torch

    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": model, "logical_cpus": os.cpu_count(), "torch": torch.__version__,
            "torch_cpu_capability": torch_capability(), "torch_threads": torch.get_num_threads(),
            "kernels": requested() if not late_libraries() else f"{requested()} (late: "
                       f"{', '.join(late_libraries())})"}
