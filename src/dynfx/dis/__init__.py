"""dynfx.dis."""
