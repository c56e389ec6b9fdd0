"""The system a run flies, described: its components, connections and parameters
(``system``), read from an SSD (``ssd``; its units and transformations ``ssd_units``, its
solver annotations ``ssd_solvers``). Describes: which file each component runs and how
(``System.route``) is what ``building.runnable`` prepared and handed it, so the system
imports nothing of ``building``.

May import: errors, cache, version, fmi
"""
