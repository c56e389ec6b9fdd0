"""The system a run flies, described: its components, connections and parameters
(``system``), read from an SSD by ``ssd``, a reader in parts: the archive's files
(``ssd_archive``), the checks every XML element goes through (``ssd_xml``), the elements
and their flattening into links (``ssd_elements``), the parameter bindings
(``ssd_bindings``), units and transformations (``ssd_units``), solver annotations
(``ssd_solvers``). Describes: which file each component runs and how (``System.route``)
is what ``building.runnable`` prepared and handed it, so the system imports nothing of
``building``.

May import: errors, cache, version, fmi
"""
