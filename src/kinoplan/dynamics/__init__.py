"""kinoplan.dynamics."""
