"""The operator's pictures (``hanml show``): the navigation map and one timeline per vehicle,
as SVG or HTML; docs/report.md.

``report_svg(mission, plan)`` draws one standalone SVG document: the map
(:mod:`~toolchain.report.map`: locations at their coordinates, edges styled by the kinds that
may use them, explored edges, obstacles, vehicles, the objective, the humans' route) above
the plan's timelines (:mod:`~toolchain.report.timelines`: labelled bars, a time axis in
minutes, the makespan). ``report_html`` wraps it in a self-contained HTML page
(:mod:`~toolchain.report.page`: no scripts, no external fonts or style sheets; a
Content-Security-Policy forbids any request) with the steps as a table. ``read_plan`` reads
the JSON that ``hanml plan --json`` prints (:mod:`toolchain.document`) and checks it against
the mission (:mod:`~toolchain.report.plan`), with positioned errors.

Every drawn thing carries stable classes and ``data-`` attributes for tests and tools:
``<g class="location" data-name="L1">``, ``<g class="edge …" data-a="L1" data-b="L5">``,
``<g class="timeline" data-vehicle="uav1">``, ``<g class="bar explore" …>``… (docs/report.md).
"""

from toolchain.report.map import human_routes, layout
from toolchain.report.page import REPORT_FORMATS, report_element, report_html, report_svg
from toolchain.report.plan import Bar, ReportPlan, plan_from_doc, read_plan
from toolchain.report.svg import SVG_NS, text_width
from toolchain.report.timelines import bar_labels, fit_label

__all__ = [
    "REPORT_FORMATS",
    "SVG_NS",
    "Bar",
    "ReportPlan",
    "bar_labels",
    "fit_label",
    "human_routes",
    "layout",
    "plan_from_doc",
    "read_plan",
    "report_element",
    "report_html",
    "report_svg",
    "text_width",
]
