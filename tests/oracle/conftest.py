# before any test module imports NumPy: its kernels held below AVX-512 (numpy_dispatch.py)
import numpy_dispatch

numpy_dispatch.hold()
