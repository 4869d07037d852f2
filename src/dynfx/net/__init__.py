"""dynfx.net."""
