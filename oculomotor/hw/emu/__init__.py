"""The parts of the emulated PTU-D46 of :mod:`oculomotor.hw.emulator`, one job each: the wire's
byte timing (:mod:`.wire`), the two axes and their motion (:mod:`.axes`), the command set and
its replies (:mod:`.commands`), the injectable faults (:mod:`.faults`) and the pseudo-terminal
that serves a unit (:mod:`.pty`). :class:`oculomotor.hw.emulator.Emulator` ties them to one
clock and one lock; import from there."""
