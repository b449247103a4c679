"""Rendering: the one strict Jinja environment, the CoHoMa template context, and the goldens."""

import os
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DOMAINS = Path(os.environ.get("HANML_DOMAINS", ROOT / "domains"))
"""The templates' directory (``HANML_DOMAINS`` overrides it; imported without jinja2)."""
