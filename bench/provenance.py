"""Which code a benchmark measured, named by its commit: results name code, never a machine's paths."""
from __future__ import annotations

import subprocess
from pathlib import Path


def revision(root: Path) -> str:
    """The commit the code tree at `root` is at (`git describe --always --dirty`: a hash, "-dirty"
    when it has uncommitted changes); "not a git checkout" for an extracted tree."""
    described = subprocess.run(["git", "-C", str(root), "describe", "--always", "--dirty"], capture_output=True, text=True)
    return described.stdout.strip() if described.returncode == 0 else "not a git checkout"


def scrubbed(text: str, scratch: Path) -> str:
    """`text` with the scratch directory a benchmark ran in written as <scratch>."""
    return text.replace(str(scratch), "<scratch>")
