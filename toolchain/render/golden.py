"""The committed reference renderings (domains/cohoma/*.anml, problems/cohoma/*.anml) and
`make domains` / `make golden`, which regenerate them."""

from __future__ import annotations

import sys
from dataclasses import dataclass

from toolchain.render.cohoma import MODELS, ModelName
from toolchain.render.environment import ROOT

REFERENCE_STEPS = ("step1", "step2", "step3")
DOMAIN_SOURCE = "problems/cohoma/step1.toml"
BATTERY_SOURCE = "problems/cohoma/battery.toml"
BATTERY_MODELS: tuple[ModelName, ...] = ("natural", "optimized")  # route refuses batteries


@dataclass(frozen=True)
class Golden:
    """One committed file: which mission and model make it, and which half it is."""

    path: str
    mission: str
    model: ModelName
    part: int  # 0: domain, 1: problem


def goldens(domains_only: bool = False) -> list[Golden]:
    out = [Golden(f"domains/cohoma/{m}.anml", DOMAIN_SOURCE, m, 0) for m in MODELS]
    if not domains_only:
        out += [
            Golden(f"problems/cohoma/{step}.{m}.anml", f"problems/cohoma/{step}.toml", m, 1)
            for step in REFERENCE_STEPS
            for m in MODELS
        ]
        for m in BATTERY_MODELS:  # the battery reference mission: its own domain too
            out += [
                Golden(f"domains/cohoma/{m}.battery.anml", BATTERY_SOURCE, m, 0),
                Golden(f"problems/cohoma/battery.{m}.anml", BATTERY_SOURCE, m, 1),
            ]
    return out


def expected(golden: Golden) -> str:
    from toolchain.mission import load_mission
    from toolchain.render.cohoma import render_model

    mission = load_mission(ROOT / golden.mission)
    return render_model(mission, golden.model, golden.mission)[golden.part]


def main(argv: list[str] | None = None) -> int:
    from toolchain.files import write_atomic
    from toolchain.render.environment import file_state

    args = sys.argv[1:] if argv is None else argv
    force = "--force" in args
    refused = 0
    for golden in goldens(domains_only="--domains" in args):
        path = ROOT / golden.path
        text = expected(golden)
        state = file_state(path)
        if state.exists and path.read_text(encoding="utf-8") == text:
            continue
        if state.exists and state.edited and not force:
            print(f"{golden.path}: edited by hand; not overwritten (FORCE=1 to override)")
            refused += 1
            continue
        write_atomic(path, text)
        print(f"wrote {golden.path}")
    return 1 if refused else 0


if __name__ == "__main__":
    raise SystemExit(main())
