"""dynfx.explosions."""
