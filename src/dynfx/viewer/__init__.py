"""dynfx.viewer."""
