"""Result files written whole or not at all: a reader (a resumed campaign, an analysis, a user)
never finds half of one after a crash or a signal."""
import os
from pathlib import Path


def write_atomically(path: Path, text: str) -> None:
    """path holds the whole text, or what it held before: written aside, then renamed over it
    (a rename within a directory is atomic on POSIX)."""
    partial = path.with_name(path.name + ".partial")
    partial.write_text(text)
    os.replace(partial, path)
