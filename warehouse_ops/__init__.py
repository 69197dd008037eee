"""warehouse-ops: discrete-event warehouse simulator."""

__version__ = "0.1.0"
