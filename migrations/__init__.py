"""Alembic environment and versions of the gate's schema (shipped inside the package)."""
