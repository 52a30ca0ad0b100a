"""armtrack.planning."""
