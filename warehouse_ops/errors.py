"""The one exception type for bad user input (exit code 2), and reading input files."""


class InputError(Exception):
    """Bad input: the message names the file, the key or line, and what is wrong."""


def read_input(path, what: str = "") -> str:
    """The text of a user's input file; unreadable or not text is an InputError naming the file."""
    from pathlib import Path
    try:
        return Path(path).read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as err:
        reason = getattr(err, "strerror", None) or "not a text file"
        raise InputError(f"{path}: cannot read{' ' + what if what else ''}: {reason}") from None
