"""From a validated sweep to its jobs: one per (point, seed), each keyed by what determines its result.

The key of a run hashes its parameters, seed, constants, stop time and metric definitions with the
content of what it runs: the scenario file, every FMU it names and the source of its Python blocks
(or, for a study function, the source of its module), and the project's code, scenarios and built
FMUs, which either may use (:func:`~experiments.sweep.shipping.project_hash`). Re-running a sweep
skips the keys already in its table; changing any of these changes the keys of its runs, so they
run again.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any

from experiments.sweep.shipping import project_hash, sha256, source_hash
from experiments.sweep.spec import Sweep

__all__ = ["Plan", "plan_sweep"]


@dataclass
class Plan:
    """The jobs of a sweep (in design order) and the files the workers need.

    Attributes
    ----------
    jobs : list of dict
        Each with ``key``, ``point`` (the swept values), ``seed`` and what the worker runs.
    files : dict
        ``{sha256: (suffix, bytes)}`` to ship.
    content : dict
        The content hashes that went into the keys (for ``sweep.json``).
    """

    jobs: list[dict[str, Any]] = field(default_factory=list)
    files: dict[str, tuple[str, bytes]] = field(default_factory=dict)
    content: dict[str, Any] = field(default_factory=dict)


def _module_of(block: str) -> str:
    return block.replace(":", ".").rpartition(".")[0]


def plan_sweep(sw: Sweep) -> Plan:
    """The jobs of ``sw`` (validated by :func:`~experiments.sweep.spec.load_sweep`)."""
    plan = Plan()
    if sw.scenario is not None:
        from cosim.api import prepare
        from cosim.scenario import load_scenario

        text = sw.scenario.read_bytes()
        scenario_digest = sha256(text)
        plan.files[scenario_digest] = (".toml", text)
        sc = load_scenario(sw.scenario)
        fmus = {}
        for name, spec in sc.slaves.items():
            if spec.fmu is not None:
                data = spec.fmu.read_bytes()
                fmus[name] = sha256(data)
                plan.files[fmus[name]] = (".fmu", data)
        blocks = source_hash(_module_of(s.block) for s in sc.slaves.values() if s.block)
        plan.content = {"scenario": scenario_digest, "fmus": fmus, "blocks": blocks, "project": project_hash()}
        record = list(prepare(sw.scenario, stop_time=sw.stop_time, progress=False).record_names)
        record += [m.variable for m in sw.metrics.values() if m.variable not in record]
        base = {"kind": "scenario", "scenario": scenario_digest, "scenario_name": sw.scenario.name, "fmus": fmus,
                "stop_time": sw.stop_time, "output": record, "timeseries": sw.timeseries,
                "metrics": [(m.name, m.function, m.variable, m.options) for m in sw.metrics.values()]}
    else:
        plan.content = {"run": sw.run, "module": source_hash([sw.run.partition(":")[0]]), "project": project_hash()}
        base = {"kind": "function", "run": sw.run}
    for point, seed in sw.runs():
        params = point if sw.scenario is not None else {**sw.constants, **point}
        ident = {"content": plan.content, "stop_time": sw.stop_time, "point": point, "constants": sw.constants,
                 "seed": seed, "metrics": base.get("metrics")}
        key = sha256(json.dumps(ident, sort_keys=True, default=str))[:32]
        plan.jobs.append({**base, "key": key, "point": point, "params": params, "seed": seed, "timeout": sw.timeout})
    return plan
