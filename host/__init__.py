"""Thermal comfort manikin host: command-line tool, ports, frame reader, TDMS writer."""
