"""Our blocks (``heli_cosim.fmus``) built as FMUs: Python FMUs of FMI 2.0 and 3.0
(``python_fmus``, their descriptions completed in ``description``) and native C FMUs
(``native``, their descriptions and C header in ``native_description``), each cached.

May import: errors, cache, version, fmus, fmi, building
"""
