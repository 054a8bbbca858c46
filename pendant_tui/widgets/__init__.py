"""Reusable pendant widgets (status bar, connection banner, axis table...)."""

from .status_bar import ConnectionBanner, StatusBar

__all__ = ["ConnectionBanner", "StatusBar"]
