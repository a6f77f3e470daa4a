"""seaskim package."""
