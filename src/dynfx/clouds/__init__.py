"""dynfx.clouds."""
