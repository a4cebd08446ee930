"""kinoplan.experiments."""
