"""Network conditions without a network: seeded fault models (loss, duplication, reordering,
delay) and an in-memory network on a fake clock that joins sans-IO engines.

Core layer: it imports only :mod:`dynfx.sansio`. The UDP relay and the faulty transport of
:mod:`dynfx.net` apply the same fault models to real sockets.
"""
