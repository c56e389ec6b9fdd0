"""Our native plant recompiled to behave as other exporters' FMUs do at the end of a run,
for tests/simulation/test_last_step.py and tests/fmi/test_fmu_ends.py (the sources it
ships changed, as tests/support/start_values.py does for the start):

* ``strict``: refuses (Error) a doStep that ends past the stop time it was told
  (fmi2SetupExperiment, fmi3EnterInitializationMode), as OpenModelica's and MapleSim's do;
* ``ends``: ends the simulation once a step reaches END (the step done), as the Reference
  FMUs' Stair does: FMI 2.0 fmi2Discard with fmi2Terminated true, FMI 3.0 doStep's
  terminateSimulation;
* ``ends_discard``: FMI 3.0, ends it as ``ends`` does but with fmi3Discard as the status
  (terminateSimulation set: still an end);
* ``ends_inside``: FMI 2.0, ends it in the step that would pass END_INSIDE, not taking
  that step (fmi2Discard, fmi2Terminated true, fmi2LastSuccessfulTime the step's start);
* ``discards``: FMI 2.0, fmi2Discard on the step from END on, fmi2Terminated false (a
  Discard that is no end: a failure).
"""
from .start_values import native_plant

END = 0.5                     # s: where ``ends`` and ``discards`` stop
END_INSIDE = 0.505            # s: ``ends_inside`` refuses the step that would pass it

_STOP_2 = ("fmi2Functions.c", "    (void)tol_defined; (void)tol; (void)stop_defined; (void)stop;\n",
           "    (void)tol_defined; (void)tol;\n    test_stop = stop_defined ? stop : 1e308;\n")
_STOP_3 = ("fmi3Functions.c",
           "    (void)tolerance_defined; (void)tolerance; (void)stop_defined; (void)stop;\n",
           "    (void)tolerance_defined; (void)tolerance;\n"
           "    test_stop = stop_defined ? stop : 1e308;\n")
_DO_STEP_2 = "    return outcome(c, state_do_step(&c->s, c->name, t, h, &message), &message);\n"
_DO_STEP_3 = "    *last_successful_time = c->s.time;\n    return status;\n"
_TERMINATED_2 = "    if (s == fmi2Terminated) { *value = fmi2False; return fmi2OK; }\n"


def _globals(file, anchor):
    """The test build's state, put before ``anchor`` (a function's first line)."""
    return (file, anchor, "static double test_stop = 1e308;\nstatic int test_terminated;\n"
            + anchor)


def _fmi2_step(before="", after=""):
    return ("fmi2Functions.c", _DO_STEP_2,
            before + "    fmi2Status status = outcome(c, state_do_step(&c->s, c->name, t, h, "
            "&message), &message);\n" + after + "    return status;\n")


def _fmi3_end(action):
    """fmi3DoStep doing ``action`` (C) once its step reached END."""
    return ("fmi3Functions.c", _DO_STEP_3, _DO_STEP_3.replace(
        "    return status;\n",
        f"    if (status == fmi3OK && t + h >= {END!r} - 1e-12) {action}\n    return status;\n"))


_STRICT_2 = ("    if (t + h > test_stop) return report_what(c, \"(test build) a step past the "
             "stop time of fmi2SetupExperiment\");\n")
_STRICT_3 = ("    if (t + h > test_stop) return report_what(c, \"(test build) a step past the "
             "stop time of fmi3EnterInitializationMode\");\n")
_TERMINATED = ("fmi2Functions.c", _TERMINATED_2,
               "    if (s == fmi2Terminated) { *value = test_terminated; return fmi2OK; }\n")
_REACHES = f"t + h >= {END!r} - 1e-12"
_GLOBALS_2 = _globals("fmi2Functions.c", "fmi2Status fmi2SetupExperiment(")

EDITS = {
    ("strict", 2): [_GLOBALS_2, _STOP_2,
                    _fmi2_step(before=_STRICT_2)],
    ("strict", 3): [_globals("fmi3Functions.c", "fmi3Status fmi3EnterInitializationMode("),
                    _STOP_3,
                    ("fmi3Functions.c", "    *early_return = fmi3False;\n    fmi3Status status",
                     "    *early_return = fmi3False;\n    *last_successful_time = t;\n"
                     + _STRICT_3 + "    fmi3Status status")],
    ("ends", 2): [_GLOBALS_2, _TERMINATED,
                  _fmi2_step(after=f"    if (status == fmi2OK && {_REACHES}) "
                             "{ test_terminated = 1; return fmi2Discard; }\n")],
    ("ends", 3): [_fmi3_end("*terminate = fmi3True;")],
    ("ends_discard", 3): [_fmi3_end("{ *terminate = fmi3True; return fmi3Discard; }")],
    ("ends_inside", 2): [_GLOBALS_2,
                         _TERMINATED,
                         _fmi2_step(before=f"    if (t + h > {END_INSIDE!r}) "
                                    "{ test_terminated = 1; return fmi2Discard; }\n")],
    ("discards", 2): [_GLOBALS_2,
                      _TERMINATED,
                      _fmi2_step(before=f"    if (t >= {END!r} - 1e-12) return fmi2Discard;\n")],
}


def ending_plant(quirk, version, plain_plant, out_dir):
    """Our native plant of FMI ``version`` (``plain_plant``, as built) with that quirk."""
    return native_plant(quirk, plain_plant, out_dir, EDITS[quirk, version])
