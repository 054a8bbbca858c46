"""Reusable pendant widgets (status bar, connection banner, axis table...)."""

from .alarm_line import AlarmLine
from .status_bar import ConnectionBanner, StatusBar

__all__ = ["AlarmLine", "ConnectionBanner", "StatusBar"]
