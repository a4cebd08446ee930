"""kinoplan.online."""
