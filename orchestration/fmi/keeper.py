"""pythonfmu's (and pythonfmu3's) interpreter keeper, emptied after each instantiation.

A plain pythonfmu 0.7 or pythonfmu3 0.3 binary (an FMU not built by our build step, so
without our launcher in front of it: fmus/common/launcher) keeps a static
``std::shared_ptr<PyState>`` that its fmi2Instantiate / fmi3InstantiateCoSimulation fill.
At exit it is destroyed twice: by the C++ static destructors (which free its control
block) and again by the library's ``__attribute__((destructor))``, whose
``finalizePythonInterpreter()`` assigns nullptr to the destroyed pointer and so runs an
atomic decrement (``lock xadd``) on the freed control block. That write into freed heap
memory lands on malloc's own bookkeeping of the free chunk; whether the process then
aborts ("corrupted double-linked list", "free(): corrupted unsorted chunks") depends on
the heap's state at exit, hence a rare abort of our master's process after a complete
run. fmpy's freeLibrary does not unload the binary (its unique C++ symbols make it
NODELETE), so the exit path is always taken.

Each pythonfmu instance holds its own reference to that PyState, so the global one is
needed only while an instance is being made. Emptying it right after each instantiation,
through the binary's own exported ``finalizePythonInterpreter()``, leaves nothing for
either exit path to destroy; a later instantiation makes a new keeper (in a Python host,
as ours is, PyState's worker thread finds the interpreter running and ends at once). Our
lock keeps our release from racing pythonfmu's copy of the pointer in an instantiation
on another thread. Binaries without that symbol (native FMUs, our launcher, which does
the same itself) are left alone.
"""
import contextlib
import threading

SYMBOL = "finalizePythonInterpreter"
_LOCK = threading.Lock()


def releaser(dll):
    """pythonfmu's keeper release of the loaded library ``dll`` (a ctypes CDLL), or None
    if the library is not a pythonfmu binary."""
    try:
        release = getattr(dll, SYMBOL)
    except AttributeError:
        return None
    release.restype, release.argtypes = None, []
    return release


@contextlib.contextmanager
def instantiating(dll):
    """Around an FMU's instantiation: afterwards (also when it failed, which may leave the
    keeper made) the keeper of a pythonfmu binary is emptied."""
    release = releaser(dll)
    if release is None:
        yield
        return
    with _LOCK:
        try:
            yield
        finally:
            release()
