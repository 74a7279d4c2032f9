"""The immutable robot models."""
