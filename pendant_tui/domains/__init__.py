"""The store's domains (see base.py). ``DEFAULT_DOMAINS`` is data: a page that needs a new area of
controller state adds its module here and one entry below; the core (store.py) is not edited."""

from __future__ import annotations

from .base import Domain, Poll
from .editor import EditorDomain
from .io import IoDomain
from .jobs import JobsDomain
from .points import PointsDomain

#: Domain classes every store gets, in sync order.
DEFAULT_DOMAINS: tuple[type[Domain], ...] = (
    JobsDomain,
    PointsDomain,
    IoDomain,
    EditorDomain,
)

__all__ = ["DEFAULT_DOMAINS", "Domain", "Poll"]
