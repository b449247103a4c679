"""Rendering: the one strict Jinja environment, the CoHoMa template context, and the goldens."""
