"""dynfx: real-time dynamic effects for networked (DIS, IEEE 1278) training simulators."""

__version__ = "0.1.0"
