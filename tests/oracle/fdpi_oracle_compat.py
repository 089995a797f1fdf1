"""Lets Safety-Gymnasium 1.0.0 (PyPI) import on Python >= 3.11.

Its asset dataclasses declare fields whose defaults are NumPy arrays (e.g. a geom's colour).
Python 3.11 refuses unhashable dataclass defaults ("mutable default ... use default_factory");
3.10 accepted them and shared one array between instances. This hook, loaded at interpreter
start by a .pth file in the oracle venv only, turns such a default into a default_factory that
hands each instance its own copy of the same array. Nothing else is changed.
"""
import dataclasses
import sys

if sys.version_info >= (3, 11):
    _get_field = dataclasses._get_field

    def _get_field_ndarray_defaults(cls, a_name, a_type, *args, **kwargs):
        default = cls.__dict__.get(a_name, dataclasses.MISSING)
        if type(default).__module__ == 'numpy' and type(default).__name__ == 'ndarray':
            setattr(cls, a_name, dataclasses.field(default_factory=lambda v=default: v.copy()))
        return _get_field(cls, a_name, a_type, *args, **kwargs)

    dataclasses._get_field = _get_field_ndarray_defaults
