"""The CPU kernels' pin (dipe.kernels): the variables it sets, that they take effect in a process
that imports dipe first, that the switch turns it off, and what a run is told."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from dipe import kernels

REPO = Path(__file__).resolve().parents[1]
PIN_VARIABLES = ("ATEN_CPU_CAPABILITY", "ONEDNN_MAX_CPU_ISA", "MKL_CBWR", "NPY_DISABLE_CPU_FEATURES",
                 "OPENCV_CPU_DISABLE", kernels.SWITCH)
IS_X86 = kernels._is_x86()
HAS_AVX2 = "avx2" in (kernels._cpu_flags() or set())


def _clean_env(**extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in PIN_VARIABLES}
    return {**env, **extra}


def _run(code: str, **extra: str) -> list[str]:
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO,
                          env=_clean_env(**extra), timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc.stdout.split()


def test_the_pin_names_only_the_opencv_features_the_cpu_has():
    if not IS_X86:
        assert kernels.pin_environment(set()) == {}
        return
    avx2_only = kernels.pin_environment({"avx", "avx2", "fma"})
    assert avx2_only["ATEN_CPU_CAPABILITY"] == "avx2"
    assert avx2_only["ONEDNN_MAX_CPU_ISA"] == "AVX2" and avx2_only["MKL_CBWR"] == "AVX2"
    assert "OPENCV_CPU_DISABLE" not in avx2_only  # nothing beyond AVX2 to disable: no warnings
    zen4 = kernels.pin_environment({"avx2", "avx512f", "avx512cd", "avx512bw", "avx512_vnni"})
    assert zen4["OPENCV_CPU_DISABLE"] == "AVX512F,AVX512-COMMON,AVX512-SKX,AVX512-CLX"
    unknown = kernels.pin_environment(None if kernels._cpu_flags() is None else {"avx2", "avx512f"})
    assert "AVX512F" in unknown["OPENCV_CPU_DISABLE"]


def test_pin_sets_only_what_is_unset_and_the_switch_turns_it_off():
    env = {"MKL_CBWR": "COMPATIBLE"}
    added = kernels.pin(env)
    if IS_X86:
        assert env["MKL_CBWR"] == "COMPATIBLE" and "MKL_CBWR" not in added  # a user's value stays
        assert env["ATEN_CPU_CAPABILITY"] == "avx2" and added["ATEN_CPU_CAPABILITY"] == "avx2"
    native = {kernels.SWITCH: "native"}
    assert kernels.pin(native) == {} and native == {kernels.SWITCH: "native"}
    with pytest.raises(ValueError, match=r"DIPE_KERNELS='avx512'.*'avx2'.*'native'"):
        kernels.requested({kernels.SWITCH: "avx512"})


@pytest.mark.skipif(not (IS_X86 and HAS_AVX2), reason="needs an x86-64 CPU with AVX2")
def test_importing_dipe_first_runs_torch_numpy_and_opencv_on_avx2():
    code = ("import dipe, torch, numpy, cv2, json; from dipe import kernels; "
            "np_found = numpy._core._multiarray_umath.__cpu_features__; "
            "print(torch.backends.cpu.get_cpu_capability(), np_found.get('X86_V4', False), "
            "kernels.identity(), kernels.notice() is None)")
    assert _run(code) == ["AVX2", "False", "None", "True"]
    # torch loaded before dipe: the pin comes too late, and the run is told so
    late = _run("import torch, dipe; from dipe import kernels; print(kernels.late_libraries()[0], "
                "'import dipe first' in kernels.notice(), kernels.identity().startswith('native:'))")
    assert late == ["torch", "True", "True"]


def test_native_kernels_are_the_machines_own_and_say_so():
    native = _run("import torch; print(torch.backends.cpu.get_cpu_capability())")[0]
    out = _run("import dipe, torch; from dipe import kernels; print(kernels.identity()); "
               "print(kernels.notice())", DIPE_KERNELS="native")
    assert out[0] == f"native:{native}"
    assert "DIPE_KERNELS=native" in " ".join(out) and "this machine's own" in " ".join(out)


def test_machine_record_names_cpu_capability_and_kernels():
    record = kernels.machine()
    assert set(record) == {"cpu", "logical_cpus", "torch", "torch_cpu_capability", "torch_threads",
                           "kernels"}
    assert record["torch"].startswith("2.") and record["cpu"]
