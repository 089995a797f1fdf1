"""NumPy's SIMD dispatch held below AVX-512, so that Safety-Gymnasium's episodes are the same bits
on the project's AVX2 and AVX-512 machines.

NumPy picks its ufunc kernels at run time by CPU; its AVX-512 ones round some results (Safety-
Gymnasium's sensors and rewards go through them) differently from its AVX2 ones, and over an
episode the difference grows: on an AVX-512 machine the recorded AVX2 episodes of a random policy
came out 0.003-0.004 apart in return on the Point and up to 1.8 on the Car, and equal to the bit
once NumPy's AVX-512 targets were disabled (2026-12-24). NumPy reads NPY_DISABLE_CPU_FEATURES
when it is imported, so hold() must run before the first `import numpy` (tests/oracle/conftest.py,
sg_episodes.py as a script); check() then asks NumPy itself.
"""
import os
import subprocess
import sys

VAR = 'NPY_DISABLE_CPU_FEATURES'
PROBE = ('from numpy.core._multiarray_umath import __cpu_features__ as f, __cpu_dispatch__ as d; '
         'print(" ".join(x for x in d if x.startswith("AVX512") and f[x]))')


def hold():
    """set NPY_DISABLE_CPU_FEATURES to the AVX-512 targets this machine would dispatch to (none on
    an AVX2 machine: nothing is set, and NumPy prints no warning)"""
    if VAR in os.environ:
        return
    if 'numpy' in sys.modules:
        raise RuntimeError('numpy_dispatch.hold() runs before numpy is imported; it was imported already')
    targets = subprocess.run([sys.executable, '-c', PROBE], capture_output=True, text=True, check=True).stdout.split()
    if targets:
        os.environ[VAR] = ' '.join(targets)


def enabled_avx512():
    from numpy.core._multiarray_umath import __cpu_dispatch__, __cpu_features__
    return [x for x in __cpu_dispatch__ if x.startswith('AVX512') and __cpu_features__[x]]


def check():
    on = enabled_avx512()
    if on:
        raise AssertionError(f'NumPy dispatches to {on}: Safety-Gymnasium episodes would not be the recorded bits; '
                             f'import numpy only after tests/oracle/numpy_dispatch.hold() (or set {VAR})')
