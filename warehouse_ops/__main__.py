"""``python -m warehouse_ops``."""
from .cli import entry

entry()
