"""Errors raised when a scan cannot be read or a curvature cannot be estimated."""

from __future__ import annotations

from ..removal.errors import InvalidParameterError, TeleosandError

__all__ = ["ScanError", "ScanFormatError"]


class ScanError(InvalidParameterError):
    """A scan's points are unusable: empty, non-finite, or too few for the neighbourhood."""


class ScanFormatError(TeleosandError, ValueError):
    """A file is not a point cloud or mesh in a supported format."""
