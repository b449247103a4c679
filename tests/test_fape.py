"""FAPE's hierarchical ANML (docs/anml.md, *FAPE's dialect*): the constructs on small
files, every file of the fape-hier corpus through check, dump and the ANML writer, and a
sample of its problems planned by Aries with plans the validator accepts."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.conftest import corpus
from toolchain import pipeline
from toolchain.anml.fape import with_domain
from toolchain.anml.parser import parse_files, parse_sources, parse_text
from toolchain.anml.writer import write, write_domain, write_problem
from toolchain.chronicles import model as m
from toolchain.chronicles.check import check
from toolchain.diagnostics import HanmlError
from toolchain.pipeline.conversion import converted
from toolchain.pipeline.sources import dump

DOMAIN = """\
type Location;
type Robot < Location with {
    variable Location at;
    predicate busy();
};
type Crane with { variable Location at; };
predicate clear(Location l);
function Location parked(Robot r);

action move(Robot r, Location a, Location b) {
    duration := 5;
    [all] r.at == a :-> b;
};
action lift(Crane k, Location l) {
    motivated;
    [all] k.at == l;
};
action deliver(Robot r, Location to) {
    motivated;
    :decomposition { [all] r.at == to; };
    :decomposition {
        constant Crane k;
        [all] contains m : lift(k, to);
        [end(m), end] contains lift(k, to);
        end = start + 3;
    };
};
"""


def _model(problem: str = "") -> m.Model:
    return parse_text(DOMAIN + problem, "x.anml")


def test_fields_are_state_variables_named_by_their_type() -> None:
    model = _model()
    fluents = {f.name: f for f in model.domain.fluents}
    # two types have a field 'at': each gets its own state variable; 'busy' is unique
    assert {"Robot_at", "Crane_at", "busy", "clear", "parked"} <= set(fluents)
    assert [p.type for p in fluents["Robot_at"].params] == [m.ObjectType("Robot")]
    assert fluents["busy"].type == m.BoolType()
    move = model.domain.action("move")
    assert move is not None
    assert move.conditions[0].expr == m.Op("==", (m.Ref("Robot_at", (m.Ref("r"),)), m.Ref("a")))


def test_a_transition_is_a_condition_where_it_starts_and_an_effect() -> None:
    move = _model().domain.action("move")
    assert move is not None
    assert move.conditions[0].interval == m.at(m.START)
    assert move.effects == (m.Effect(m.ALL, m.Ref("Robot_at", (m.Ref("r"),)), ":=", m.Ref("b")),)


def test_decompositions_are_methods_of_a_task_and_free_actions_an_insert_task() -> None:
    model = _model("instance Robot r1;\ninstance Location L;\ndeliver(r1, L);\n")
    d = model.domain
    assert [t.name for t in d.tasks] == ["deliver", "insert", "insert_one"]
    deliver = [x for x in d.methods if x.task is not None and x.task.name == "deliver"]
    assert [x.name for x in deliver] == ["deliver_1", "deliver_2"]
    second = deliver[1]
    assert [p.name for p in second.params] == ["r", "to", "k"]  # the local constant
    assert [(s.label, s.task) for s in second.subtasks] == [("m", "lift"), ("lift", "lift")]
    # contains: inside the interval; bounds that are the method's own start or end are implied
    assert (
        m.Constraint(m.Op("<=", (m.Ref("end", (m.Ref("m"),)), m.Ref("start", (m.Ref("lift"),)))))
        in second.constraints
    )
    assert not any(m.START in k.expr.args for k in second.constraints if isinstance(k.expr, m.Op))
    # only 'move' is not motivated: the only action inserted freely
    free = [x for x in d.methods if x.task == m.Ref("insert_one")]
    assert [x.name for x in free] == ["insert_move"]
    goal = model.problem.init.subtasks
    assert [s.task for s in goal] == ["deliver", "insert"]
    assert [d.message for d in check(model) if d.severity == "error"] == []


def test_fape_reads_back_through_hanml_anml() -> None:
    model = _model("instance Robot r1;\ninstance Location L;\n[all] contains deliver(r1, L);\n")
    assert parse_text(write(model), "y.anml") == model


def test_unknown_field_is_a_positioned_error() -> None:
    with pytest.raises(HanmlError) as info:
        _model("action a(Crane k) { [start] k.busy == true; };\n")
    (diagnostic,) = info.value.diagnostics
    assert diagnostic.message == "type 'Crane' has no field 'busy'"
    assert diagnostic.span is not None and (diagnostic.span.file, diagnostic.span.line) == (
        "x.anml",
        28,
    )


def test_fape_hierarchy_and_hanml_tasks_do_not_mix() -> None:
    with pytest.raises(HanmlError) as info:
        _model("task t();\n")
    assert "cannot be mixed" in str(info.value)


def test_single_equals_still_gets_its_hint_in_a_condition() -> None:
    with pytest.raises(HanmlError) as info:
        parse_text("action a() {\n  [start] x = true;\n};\n", "x.anml")
    assert "unexpected '='" in str(info.value)


def test_problem_files_are_read_after_their_domain(tmp_path: Path) -> None:
    (tmp_path / "d.dom.anml").write_text("type T;\n")
    problem = tmp_path / "d.p1.pb.anml"
    problem.write_text("instance T t;\n")
    assert with_domain([problem]) == [tmp_path / "d.dom.anml", problem]
    assert with_domain([problem, tmp_path / "d.dom.anml"]) == [tmp_path / "d.dom.anml", problem]
    assert [o.name for o in parse_files([problem]).objects] == ["t"]


def test_fmt_keeps_a_fape_file_in_fapes_dialect(tmp_path: Path) -> None:
    """fmt lays out the file's own tokens (toolchain/anml/layout.py): nothing is translated."""
    path = tmp_path / "x.dom.anml"
    path.write_text(DOMAIN)
    pipeline.fmt([path], write=True)
    formatted = path.read_text()
    assert "with" in formatted and pipeline.fmt([path], check=True).code == 0
    original = tmp_path / "y.dom.anml"
    original.write_text(DOMAIN)
    assert pipeline.dump(pipeline.parse([path])) == pipeline.dump(pipeline.parse([original]))


# ------------------------------------------------------------------- the corpus


def _corpus_files() -> list[Path]:
    return sorted(corpus("fape-hier").glob("*/*.anml"))


def test_every_fape_file_checks_dumps_and_writes_back() -> None:
    files = _corpus_files()
    assert len(files) == 97
    failures = []
    for path in files:
        try:
            model = pipeline.load([path])
            assert dump(model)
            assert "domain.anml" in converted(model, "anml", [path], "anml")
            back = [
                ("d.anml", write_domain(model.domain)),
                ("p.anml", write_problem(model.problem)),
            ]
            assert parse_sources(back) == model
        except HanmlError as error:
            failures.append(f"{path.name}: {error}")
    assert failures == []


SAMPLE = [
    "blocks_ipc2-hier/blocks_ipc2-hier.p04-0",
    "handover-hier/handover-hier.1",
    "docks-hier/hier.move",
]
SLOW_SAMPLE = [
    "blocks_ipc2-hier/blocks_ipc2-hier.p04-2",
    "blocks_ipc2-hier/blocks_ipc2-hier.p05-1",
    "logistics_ipc2-hier/logistics_ipc2-hier.p04-0",
    "logistics_ipc2-hier/logistics_ipc2-hier.p04-1",
    "logistics_ipc2-hier/logistics_ipc2-hier.p04-2",
    "logistics_ipc2-hier/logistics_ipc2-hier.p05-0",
    "docks-hier/hier.unco",
    "docks-hier/hier.bring",
]


def _plan(name: str) -> None:
    path = corpus("fape-hier") / f"{name}.pb.anml"
    job = pipeline.plan([path], mode="first", timeout=120)
    assert job.result.status in ("solved", "optimal"), job.result.message
    assert job.validation is not None and job.violations == ()
    assert job.plan.actions or name.endswith("unco")  # unco: the goal holds at the start


@pytest.mark.aries
@pytest.mark.parametrize("name", SAMPLE)
def test_fape_problems_plan_with_valid_plans(name: str) -> None:
    _plan(name)


@pytest.mark.aries
@pytest.mark.slow
@pytest.mark.parametrize("name", SLOW_SAMPLE)
def test_more_fape_problems_plan_with_valid_plans(name: str) -> None:
    _plan(name)


def test_a_read_fape_hierarchy_is_marked_inexact() -> None:
    assert _model().inexact is not None
    assert parse_text("type L;\nvariable L here;\n", "plain.anml").inexact is None


@pytest.mark.aries
def test_no_plan_for_fapes_files_is_no_proof() -> None:
    # tms p01: FAPE's integer time fits bakeStructure's 18 units into a fire of 20 with '<'
    # on both sides; with Aries's finer separation of events the encoding has no plan
    path = corpus("fape-hier") / "tms-hier" / "tmshier.p01.pb.anml"
    with pytest.raises(HanmlError) as error:
        pipeline.plan([path], mode="first", timeout=60)
    assert error.value.exit_code == 4
    assert "no proof" in str(error.value) and "no plan exists" not in str(error.value)
