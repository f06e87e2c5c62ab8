"""Wire protocol v1 of the thermal comfort manikin, shared unchanged by firmware and host.

Pure Python on the subset common to CPython and MicroPython: no typing, no dataclasses, no match.
Modules: ``constants`` (numbers), ``messages`` (the one table of message layouts), ``framing``
(COBS and CRC-32, allocation-free), ``fixed`` (float32 bit patterns from fixed-point integers),
``codec`` (encoders and the stream decoder), ``manikin`` (the default sensor layout).
See docs/protocol.md.
"""
