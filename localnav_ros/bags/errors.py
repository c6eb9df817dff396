"""Errors of the bag layer."""


class BagError(Exception):
    """A bag cannot be found, opened, read to its end or written."""
