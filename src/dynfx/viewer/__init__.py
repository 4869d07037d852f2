"""dynfx.viewer: the only package that imports Panda3D (the viewer shell and one module per tool).

Importing this package does not import Panda3D; its modules do, so the numpy core and the
non-graphical commands never pay for it.
"""
