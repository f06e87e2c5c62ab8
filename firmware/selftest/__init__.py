"""MicroPython-side checks run by tests/test_firmware_*.py under the unix port (never deployed).

Each module prints one JSON object of results on stdout; the pytest side asserts on it, so
expectations (datasheet examples, tolerances) live in the tests and the checks stay plain.
"""
