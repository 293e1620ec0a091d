"""Python side of caves_vision: tag images drawn from libapriltag's own bitmaps."""
