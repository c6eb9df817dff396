"""Errors of the message layer."""


class MsgError(Exception):
    """A message type is unknown, a field is wrong, or a message does not fit its encoding."""
