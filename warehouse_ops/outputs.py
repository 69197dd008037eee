"""Writing a run's files: staged in a temp folder, moved into place at the end."""
from __future__ import annotations

import json
import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path


@contextmanager
def staged(out_dir: Path):
    """A temp folder beside *out_dir*; its files replace those in *out_dir* only on success."""
    out_dir.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=".staging-", dir=out_dir))
    try:
        yield tmp
        for f in sorted(tmp.iterdir()):
            os.replace(f, out_dir / f.name)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def write_json(path: Path, data: dict) -> None:
    """JSON with NaN written as null."""
    def clean(v):
        return None if isinstance(v, float) and v != v else v
    path.write_text(json.dumps({k: clean(v) for k, v in data.items()}, indent=2) + "\n")
