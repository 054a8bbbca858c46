"""Reusable pendant widgets (status bar, connection banner, axis table...)."""

from .alarm_line import AlarmLine, AlarmRoom
from .status_bar import ConnectionBanner, StatusBar

__all__ = ["AlarmLine", "AlarmRoom", "ConnectionBanner", "StatusBar"]
