"""The one exception type for bad user input (exit code 2)."""


class InputError(Exception):
    """Bad input: the message names the file, the key or line, and what is wrong."""
