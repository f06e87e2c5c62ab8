"""The simulated board: fake SPI/I2C buses with register-level fake chips, driven by a lumped
ThermoCab model on a virtual clock. Runs under the MicroPython unix port (see ``board``)."""
