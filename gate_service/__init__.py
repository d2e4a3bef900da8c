"""The gate: a statistics-first service that certifies or refutes cross-embodiment claims."""

__version__ = "0.1.0"
