"""The build steps and the C toolchain: our blocks (``heli_cosim.fmus``) as Python FMUs of
FMI 2.0 and 3.0 (``python_fmus``, their descriptions completed in ``description``), as
native C FMUs (``native``, their descriptions and C header in ``native_description``),
compiled by ``toolchain``; every product cached (``heli_cosim.cache``).

Builds files; never instantiates an FMU.

May import: errors, cache, version, fmus
"""
