"""armtrack.control."""
