"""armtrack.sim."""
