"""Rendering: the one strict Jinja environment, the CoHoMa template context, and safe writes."""
