"""Plain data across a process boundary: the codec of :mod:`pdlib.protocol`, by its old name."""

from ..protocol import MAX_DEPTH, MAX_ITEMS, Refused, decode, dumps, encode, loads

__all__ = ["MAX_DEPTH", "MAX_ITEMS", "Refused", "decode", "dumps", "encode", "loads"]
