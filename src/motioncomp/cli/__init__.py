"""Thin tyro layer over the library."""
