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


def read_json_object(path, missing: str) -> dict:
    """A user's JSON file that holds one object; missing (*missing* says what it is), unreadable or other JSON
    is an InputError naming the file."""
    import json
    from pathlib import Path
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: missing ({missing})")
    try:
        data = json.loads(read_input(path))
    except ValueError:
        raise InputError(f"{path}: not valid JSON (a corrupt or foreign file)") from None
    if not isinstance(data, dict):
        raise InputError(f"{path}: expected a JSON object")
    return data
