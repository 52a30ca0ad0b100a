"""armtrack.experiments."""
