"""Hardware-in-the-loop tests: the real firmware under the MicroPython unix port, the real host."""
