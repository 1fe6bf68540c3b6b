"""Co-simulation master: scenarios of FMUs and Python blocks.

>>> import cosim
>>> result = cosim.simulate("experiments/scenarios/pitch_levelling.toml", stop_time=2.0)  # doctest: +SKIP
>>> result.to_pandas(); result.to_mat("out.mat"); result.plot("out.png")           # doctest: +SKIP

Roles after libcosim: slaves (:mod:`cosim.slaves`), the algorithm
(:mod:`cosim.algorithm`), observers (:mod:`cosim.observers`), manipulators
(:mod:`cosim.manipulators`) and the execution (:mod:`cosim.execution`).
"""

from cosim.api import prepare, simulate
from cosim.block import PythonBlock
from cosim.connections import Connection
from cosim.errors import ScenarioError, SlaveError
from cosim.execution import Execution
from cosim.manipulators import Event
from cosim.results import Result, load_result
from cosim.scenario import Scenario, load_scenario
from cosim.system import System

__all__ = ["simulate", "prepare", "PythonBlock", "Connection", "ScenarioError", "SlaveError", "Execution", "Event",
           "Result", "load_result", "Scenario", "load_scenario", "System"]
