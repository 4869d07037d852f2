"""dynfx.winds."""
