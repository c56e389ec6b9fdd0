"""The build steps and the C toolchain (``toolchain``, ``platforms``): others' FMUs compiled
from their sources (``sources``) or made to run in a process of their own, under wine or
isolated (``out_of_process``, with the proxy and server in ``fmu_server/``); every product
cached (``heli_cosim.cache``). ``runnable`` decides for each component of a system which of
these its FMU needs and prepares it once before a run, handing the system its answers.

Builds files; never instantiates an FMU. It reads others' FMUs' model descriptions
through ``fmi`` (for their sources: ``sources``; to run them in a process of their own:
``out_of_process``; which of them a component needs: ``runnable``).

May import: errors, cache, version, fmus, fmi
"""
