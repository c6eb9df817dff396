"""The one exception of the segmentation subpackage."""


class SegmentationError(Exception):
    """A segmentation model, mapping table or input that cannot be used; the message says why and how to fix it."""
