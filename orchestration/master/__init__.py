"""The master that steps a system: ``master`` (the run), its couplings (``couplings``:
ordered, jacobi, jacobi-ns, one class each), the loops that walk the points (``loops``:
the Python one and the compiled hot path, ``stepper``), the clocks' ticks (``clocking``),
multi-rate (``multirate``), what is read each point (``selection``) and the stop requests
of Ctrl-C and SIGTERM (``interrupt``).

May import: errors, cache, version, fmi, building, system
"""
