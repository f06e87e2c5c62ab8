"""Boards: ``pico`` (real machine.SPI/I2C/Pin/WDT) and ``sim`` (fake buses and the ThermoCab)."""
