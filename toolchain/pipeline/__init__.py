"""The pipeline: every job the CLI offers, as plain functions over files and models.

The jobs live by concern: :mod:`~toolchain.pipeline.sources` (reading planning files,
missions and events; ``check``, ``fmt``, ``dump``), :mod:`~toolchain.pipeline.planning`
(``plan``, ``validate``), :mod:`~toolchain.pipeline.conversion` (``convert``),
:mod:`~toolchain.pipeline.optimizing` (``optimize``) and
:mod:`~toolchain.pipeline.missions` (``render``, ``replan``, ``advance``, ``show``). The CLI
calls them through this module only, so its wiring is tested with them patched here.
"""

from toolchain.pipeline.conversion import TARGET_SUFFIX, convert_files, converted
from toolchain.pipeline.missions import (
    NextMission,
    advance,
    render,
    render_model,
    replan,
    show,
)
from toolchain.pipeline.optimizing import OptimizeJob, explanation, optimize_files
from toolchain.pipeline.outcome import Outcome
from toolchain.pipeline.planning import (
    DEFAULT_MODEL,
    FALLBACK_MODEL,
    PLAN_FORMATS,
    ModelChoice,
    PlanJob,
    ValidationJob,
    ipc_plan,
    minutes,
    mission_model,
    model_name,
    output_format,
    plan,
    plan_output,
    plan_text,
    planning_model,
    validate,
    validate_plan,
)
from toolchain.pipeline.sources import (
    LANGUAGES,
    Formatted,
    dump,
    fmt,
    format_file,
    input_language,
    load,
    load_events,
    load_mission,
    parse,
    summary,
)
from toolchain.validate import EXIT_INVALID_PLAN

__all__ = [
    "DEFAULT_MODEL",
    "EXIT_INVALID_PLAN",
    "FALLBACK_MODEL",
    "LANGUAGES",
    "PLAN_FORMATS",
    "TARGET_SUFFIX",
    "Formatted",
    "ModelChoice",
    "NextMission",
    "OptimizeJob",
    "Outcome",
    "PlanJob",
    "ValidationJob",
    "advance",
    "convert_files",
    "converted",
    "dump",
    "explanation",
    "fmt",
    "format_file",
    "input_language",
    "ipc_plan",
    "load",
    "load_events",
    "load_mission",
    "minutes",
    "mission_model",
    "model_name",
    "optimize_files",
    "output_format",
    "parse",
    "plan",
    "plan_output",
    "plan_text",
    "planning_model",
    "render",
    "render_model",
    "replan",
    "show",
    "summary",
    "validate",
    "validate_plan",
]
