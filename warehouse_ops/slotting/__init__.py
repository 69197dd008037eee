"""Slotting policies: one protocol, looked up by name."""
from .base import SLOTTERS, SlotContext, SlottingPolicy, make_slotter

__all__ = ["SLOTTERS", "SlotContext", "SlottingPolicy", "make_slotter"]
