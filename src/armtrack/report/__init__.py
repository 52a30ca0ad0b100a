"""armtrack.report."""
