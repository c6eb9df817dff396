"""The one exception of the viz subpackage."""


class VizError(Exception):
    """A recording that cannot be written or a message that cannot be shown; the message says why."""
