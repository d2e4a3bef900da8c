"""Stand-and-reach for the humanoids and bipeds (docs/tasks.md)."""
