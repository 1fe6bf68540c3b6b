"""Slaves: FMUs (Co-Simulation and Model Exchange), Python blocks and function mocks."""

from cosim.slaves.base import INTERPOLATION_MODES, Slave
from cosim.slaves.function import FunctionSlave
from cosim.slaves.python_block import BlockSlave, load_block_class

__all__ = ["Slave", "INTERPOLATION_MODES", "FunctionSlave", "BlockSlave", "load_block_class"]
