"""Routing policies: one protocol, looked up by name."""
from .base import ROUTERS, Router, make_router

__all__ = ["ROUTERS", "Router", "make_router"]
