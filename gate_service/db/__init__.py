"""Storage: SQLAlchemy models, engines, and the store functions routes call."""
