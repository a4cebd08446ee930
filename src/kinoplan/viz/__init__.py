"""kinoplan.viz."""
