"""Register-level drivers, one chip per module: the bus is passed in, buffers are made once,
readings are fixed-point small ints, and nothing is allocated per reading."""
