"""A short mission in our master, as a process of its own for valgrind (test_memcheck.py):
the FMUs are built beforehand (outside valgrind), their paths given on the command line.

Usage: python memcheck_mission.py MISSION STOP LOOP BLOCK=PATH.fmu... (all four blocks)
LOOP is the loop the run must use ("compiled": stepper.c, "python"); prints the loop
used and the rows recorded; exit 0 only if the run completed in that loop."""
import sys

from heli_cosim.analysis.tracking import MISSIONS
from heli_cosim.master.master import Master
from heli_cosim.output.recorders import MemoryRecorder
from heli_cosim.helicopter.structure import read_loop


def main(argv):
    mission, stop, loop, *assignments = argv
    system = read_loop(fmus=dict(a.split("=", 1) for a in assignments))   # (none built)
    system.set_parameter("reference", "mission", MISSIONS[mission]["code"])
    memory = MemoryRecorder()
    master = Master(system)
    result = master.run(float(stop), [memory])
    print(f"loop {master.loop_used} rows {len(memory.rows)}")
    if not result.completed:
        print(f"failed: {result.error}", file=sys.stderr)
        return 1
    return 0 if master.loop_used == loop else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
