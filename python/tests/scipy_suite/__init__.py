"""SciPy 1.17's own tests with hermite's classes in SciPy's place (a package, so that its conftest does not shadow python/tests/conftest.py)."""
