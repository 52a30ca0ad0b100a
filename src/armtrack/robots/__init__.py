"""armtrack.robots."""
