"""What an SSD's OMSimulator annotation asks of a system's solution, and what a run does.

OMSimulator writes into every system an ``org.openmodelica`` annotation whose
``oms:SimulationInformation`` says how the system is solved. A strongly coupled system
(its components model-exchange FMUs) has an ``oms:VariableStepSolver`` (``description``
"cvode" or "euler", ``relativeTolerance``, ``minimumStepSize``, ``maximumStepSize``,
``initialStepSize``): OMSimulator integrates all its FMUs as one ODE. A weakly coupled
one (co-simulation) has an ``oms:FixedStepMaster`` (``stepSize``) or an
``oms:VariableStepMaster``; OMSimulator reads the first solver element it knows
(Model::getSystemTypeHelper), and so do we.

* VariableStepSolver "cvode": carried out: the system's components solved together
  (fmi.together), one CVODE at its relativeTolerance, its maximumStepSize CVODE's largest
  step (the minimum and initial step sizes are left to CVODE); a system of one such FMU
  is that FMU integrated alone by CVODE.
* VariableStepSolver of another method ("euler"), FixedStepSolver: the same, CVODE in
  place of that method: a run says so on the terminal.
* FixedStepMaster: the top system's stepSize is the communication step (ssd.py).
* VariableStepMaster: our master steps at a fixed step in its place: said too.

``solution`` gives, for one system: (Together or None, the note for validate, the line a
run says of a replaced algorithm or None, whether its components run model exchange).
"""
from ..fmi.together import Together

SOLVERS = ("VariableStepSolver", "FixedStepSolver", "VariableStepMaster", "FixedStepMaster")


def _number(el, name):
    try:
        value = float(el.get(name))
    except (TypeError, ValueError):
        return None
    return value if value > 0 else None


def solver_of(annotation, ns):
    """(kind, element) of the first solver the annotation's SimulationInformation names,
    or (None, None)."""
    info = annotation.find("oms:Annotations/oms:SimulationInformation", ns) \
        if annotation is not None else None
    for kind in SOLVERS if info is not None else ():
        el = info.find(f"oms:{kind}", ns)
        if el is not None:
            return kind, el
    return None, None


def solution(annotation, ns, names, where):
    """What the run does of one system's solver (see the module docstring); ``names``
    are the flat names of the system's components, ``where`` names the system."""
    kind, el = solver_of(annotation, ns)
    if kind is None:
        return None, None, None, False
    method = el.get("description") or ""
    listed = ", ".join(names) or "no component"
    if kind in ("VariableStepSolver", "FixedStepSolver"):
        tolerance, max_step = _number(el, "relativeTolerance"), _number(el, "maximumStepSize")
        own = f"oms:{kind} '{method}'"
        replaced = None if kind == "VariableStepSolver" and method == "cvode" else \
            f"{where}: OMSimulator's {own} replaced by CVODE (one over the states of {listed})"
        how = "one CVODE over the states of " + listed if len(names) > 1 else \
            f"{listed} integrated alone by CVODE"
        note = (f"solved together: {how}" if len(names) > 1 else how) + \
            (f", relative tolerance {tolerance:g}" if tolerance else "") + \
            (f", largest step {max_step:g} s" if max_step else "") + \
            (f" (in place of {method or kind})" if replaced else f" ({own})")
        together = Together(tuple(names), f"{where}: {own}", tolerance, max_step) \
            if len(names) > 1 else None
        return together, note, replaced, True
    if kind == "VariableStepMaster":
        replaced = (f"{where}: OMSimulator's oms:VariableStepMaster '{method}' replaced by "
                    "our master at a fixed communication step")
        return None, "replaced: a fixed-step master in place of oms:VariableStepMaster", \
            replaced, False
    return None, None, None, False
