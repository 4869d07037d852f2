"""dynfx.terrain."""
