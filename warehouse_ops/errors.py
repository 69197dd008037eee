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


def read_policy_meta(path, missing: str, **expected) -> dict:
    """A policy folder's ``policy.json`` (read as :func:`read_json_object`), each key of *expected* holding its value."""
    meta = read_json_object(path, missing)
    for key, want in expected.items():
        if meta.get(key) != want:
            raise InputError(f"{path}: key {key}: expected {want!r}, got {meta.get(key)!r}")
    return meta


def require_keys(path, meta: dict, key: str, names) -> None:
    """An InputError naming *path* and *key* unless ``meta[key]`` is an object holding every one of *names*."""
    part = meta.get(key)
    missing = [k for k in names if not isinstance(part, dict) or k not in part]
    if missing:
        raise InputError(f"{path}: key {key}: missing {', '.join(missing)}")
