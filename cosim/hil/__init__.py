"""Hardware in the loop: a platform on a serial port in place of its FMU (``docs/hil-protocol.md``).

``protocol`` (frames, payloads, the host's parser), ``link`` (pyserial, handshake, counters),
``slave`` (the adapter, :class:`~cosim.hil.slave.SerialSlave`), ``scenario`` (``serial = ...``,
``--hil``), ``delay`` (the link's timing in simulation), ``firmware`` and ``emulator`` (the
device side), ``record``, ``emulated`` and ``report`` (runs against the emulator), ``budget``.
"""
