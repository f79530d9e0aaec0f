"""Executable checks of the paper's statements, one module per statement, keyed by label.

``theorems.registry.load_all()`` imports every module; ``repro check`` and the test suite run
each registered check, and its negative control, on every space it names.
"""
