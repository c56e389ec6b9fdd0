"""Many runs: the robustness campaign over uncertain plants (``montecarlo``), the Lemma 1
gain sweep (``sweep``), the mission with and without RCITA (``compare``), and Dask, which
spreads the runs over worker processes (``cluster``). Each is a plain function with typed
settings in and a result object out: the command line and the API wrap the same call.

May import: errors, cache, version, fmi, building, system, ssp, master, realtime, output, running, analysis, blocks, helicopter
"""
