"""The master that steps a system: ``master`` (its couplings), its compiled hot path
(``stepper``), the clocks' ticks (``clocking``), what is read each point (``selection``)
and the stop requests of Ctrl-C and SIGTERM (``interrupt``).

May import: errors, cache, version, fmi, building, system
"""
