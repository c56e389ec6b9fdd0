"""FMI instances and standards: one FMU instance (``component.Component``) of FMI 2.0 or
FMI 3.0 on fmpy, what fails and how it is told (``failures``), an FMU's model description
read once (``model_description``), what differs between the two standards (``standards``),
batched typed value access (``values``) and each FMU unpacked once into the cache
(``unpack``).

Knows nothing of helicopters, systems or runs.

May import: errors, cache
"""
