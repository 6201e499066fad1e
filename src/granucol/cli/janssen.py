"""Janssen commands (being written)."""
