"""Optional dependencies, imported when first needed, with an ImportError naming the extra."""

from __future__ import annotations

import importlib
from typing import Any


def require(module: str, needed_by: str, extra: str, package: str, instead: str) -> Any:
    """``module`` imported, or an ImportError saying that ``needed_by`` needs ``package``,
    which ``pip install 'mko[extra]'`` brings, and what ``instead`` needs nothing."""
    try:
        return importlib.import_module(module)
    except ImportError as e:
        raise ImportError(
            f"{needed_by} needs {package}, which is not installed: pip install 'mko[{extra}]' "
            f"(or pip install {package}). {instead} needs nothing."
        ) from e
