"""The system a run flies, described: its components, connections and parameters
(``system``), read from an SSD (``ssd``; its units and transformations ``ssd_units``, its
solver annotations ``ssd_solvers``). Describes; building an FMU to run is ``building``'s.

May import: errors, cache, version, fmi, building
"""
