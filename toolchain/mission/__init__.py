"""Missions: the TOML mission format (docs/mission.md), its validation, and the derived
quantities (durations, usable/blocked edges, complete graphs) that templates need."""

from toolchain.mission.errors import MissionDiagnostic, MissionError
from toolchain.mission.load import load_mission, parse_mission
from toolchain.mission.model import (
    MODES,
    MOVES,
    ROOT_OBSTACLE,
    Batteries,
    Battery,
    Edge,
    Goal,
    Kind,
    Location,
    Mission,
    Mode,
    Move,
    Obstacle,
    ObstacleType,
    Units,
    Vehicle,
)
from toolchain.mission.write import to_toml

__all__ = [
    "MODES",
    "MOVES",
    "ROOT_OBSTACLE",
    "Batteries",
    "Battery",
    "Edge",
    "Goal",
    "Kind",
    "Location",
    "Mission",
    "MissionDiagnostic",
    "MissionError",
    "Mode",
    "Move",
    "Obstacle",
    "ObstacleType",
    "Units",
    "Vehicle",
    "load_mission",
    "parse_mission",
    "to_toml",
]
