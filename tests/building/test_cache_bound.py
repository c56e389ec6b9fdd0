"""The cache bounded (orchestration/cache.py): past its size limit the least recently
used entries go, never one a living process holds; concurrent processes under eviction
pressure all get whole entries; ``heli-cosim cache`` lists, prunes and clears; the limit
and the place come from the variables or the config file."""
import os
import shutil
import subprocess
import sys
import textwrap
import time

import pytest

from heli_cosim import cache
from heli_cosim.cli.main import main

KB = 1024
COMMAND = [sys.executable, "-m", "heli_cosim.cli.main"]

# a process that uses entries of the cache (200 kB each, their bytes a function of their
# name), checks each whole when it gets it and all of them whole before it exits
USER = textwrap.dedent("""
    import random, sys, time
    from pathlib import Path
    from heli_cosim.cache import ensure
    seed, uses, hold = int(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3])
    rng = random.Random(seed)
    def data(name):
        return (name.encode() * 20000)[:200 * 1024]
    def valid(name):
        return lambda p: p.is_file() and p.read_bytes() == data(name)
    used, made = {}, []
    for _ in range(uses):
        name = f"e{rng.randrange(40)}"
        target = ensure(Path(sys.argv[4]) / name / "data.bin",
                        lambda p, n=name: made.append(n) or p.write_bytes(data(n)), valid(name))
        assert target.read_bytes() == data(name), name
        used[name] = target
        time.sleep(rng.random() * 0.05)
    time.sleep(hold)
    bad = [n for n, t in used.items() if not valid(n)(t)]
    assert not bad, f"evicted while held: {bad}"
    print(' '.join(made))
""")


def user(folder, seed, uses=8, hold=0.0, limit="1M"):
    env = dict(os.environ, HELI_COSIM_CACHE=str(folder), HELI_COSIM_CACHE_SIZE=limit)
    return subprocess.Popen([sys.executable, "-c", USER, str(seed), str(uses), str(hold),
                             str(folder)], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def test_concurrent_processes_under_eviction_pressure_keep_what_they_hold(tmp_path):
    """Three rounds of four processes, each using 8 of 40 entries of 200 kB on a cache of
    1 MB: every process finds every entry it holds whole to its end, entries of the
    processes gone are evicted, and a prune brings the cache within its limit."""
    folder = tmp_path / "cache"
    made = set()
    for round_ in range(3):
        users = [user(folder, 10 * round_ + k, hold=0.3) for k in range(4)]
        for p in users:
            out, err = p.communicate(timeout=300)
            assert p.returncode == 0, err
            made.update(out.split())
    assert len(cache.entries(folder)) < len(made)       # the others evicted
    cache.prune(KB * KB, folder)
    assert sum(e.size for e in cache.entries(folder)) <= KB * KB
    assert not list(folder.rglob("*.partial"))


def test_a_held_entry_is_never_evicted_and_is_listed_in_use(tmp_path, monkeypatch, capsys):
    folder = tmp_path / "cache"
    monkeypatch.setenv("HELI_COSIM_CACHE", str(folder))
    first = user(folder, 1, uses=1, hold=0)
    first.communicate(timeout=120)                      # an entry no one holds now
    holder = user(folder, 2, uses=1, hold=30)           # one held for 30 s
    deadline = time.monotonic() + 120
    while len(cache.entries(folder)) < 2 or not any(e.held for e in cache.entries(folder)):
        assert time.monotonic() < deadline and holder.poll() is None
        time.sleep(0.05)
    held = [e.path for e in cache.entries(folder) if e.held]
    assert main(["cache"]) == 0
    listing = capsys.readouterr().out
    assert "in use" in listing and str(held[0].relative_to(folder)) in listing
    assert main(["cache", "--prune", "--max-size", "1"]) == 0
    assert [e.path for e in cache.entries(folder)] == held
    assert main(["cache", "--clear"]) == 0
    assert "1 kept in use" in capsys.readouterr().out
    assert [e.path for e in cache.entries(folder)] == held and held[0].is_file()
    holder.kill()
    holder.wait()
    assert main(["cache", "--clear"]) == 0                # released by its death
    assert cache.entries(folder) == []


def test_the_least_recently_used_go_first(tmp_path):
    folder = tmp_path / "cache"
    for k, name in enumerate("abcd"):
        target = cache.ensure(folder / name / "x", lambda p: p.write_bytes(bytes(100 * KB)),
                              lambda p: p.is_file())
        lock = target.with_name(".x.lock")
        os.utime(lock, (1000 + k, 1000 + k))           # a used first, d last
    cache._HELD.clear()                               # (this process lets them go)
    evicted = cache.prune(250 * KB, folder)
    assert [e.path.parent.name for e in evicted] == ["a", "b"]
    assert sorted(e.path.parent.name for e in cache.entries(folder)) == ["c", "d"]


def test_runs_at_once_on_a_cache_far_over_its_limit(tmp_path, fmu_cache):
    """Three runs started together on a copy of the tests' cache, limited to 256 kB (less
    than one FMU): each evicts what the others do not hold, and all complete."""
    folder = tmp_path / "cache"
    shutil.copytree(fmu_cache, folder, ignore=shutil.ignore_patterns("*.partial"))
    env = dict(os.environ, HELI_COSIM_CACHE=str(folder), HELI_COSIM_CACHE_SIZE="256K")
    runs = [subprocess.Popen([*COMMAND, "run", "--mission", "hover", "--stop-time", "1",
                              *native, "--out", str(tmp_path / f"r{k}")], env=env,
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
            for k, native in enumerate([[], [], ["--native"]])]
    for run in runs:
        _, err = run.communicate(timeout=900)
        assert run.returncode == 0, err
    for k in range(3):
        assert (tmp_path / f"r{k}" / "summary.json").is_file()


def test_the_limit_and_the_place_from_the_config_file(tmp_path, monkeypatch, capsys):
    config = tmp_path / "config.toml"
    config.write_text(f'[cache]\npath = "{tmp_path / "elsewhere"}"\nsize = "3M"\n')
    monkeypatch.setenv("HELI_COSIM_CONFIG", str(config))
    monkeypatch.delenv("HELI_COSIM_CACHE", raising=False)
    monkeypatch.delenv("HELI_COSIM_CACHE_SIZE", raising=False)
    assert cache.cache_dir() == tmp_path / "elsewhere"
    assert cache.size_limit() == 3 * KB * KB
    monkeypatch.setenv("HELI_COSIM_CACHE_SIZE", "2G")           # the variable first
    assert cache.size_limit() == 2 * KB ** 3
    monkeypatch.delenv("HELI_COSIM_CACHE_SIZE")
    config.write_text('[cache]\nsize = "lots"\n')
    assert main(["cache"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "config.toml: [cache] size lots" in err


def test_a_make_that_fails_leaves_no_lock_behind(tmp_path, monkeypatch):
    """A process whose make of an entry failed (a build error, a full disk) holds nothing
    of it: another process makes the entry at once (it waited for ever behind the failed
    one's shared lock)."""
    monkeypatch.setenv("HELI_COSIM_CACHE", str(tmp_path))
    target = tmp_path / "entry" / "data.bin"

    def failing(path):
        raise OSError(28, "No space left on device")

    with pytest.raises(OSError):
        cache.ensure(target, failing, lambda p: p.is_file())
    other = subprocess.run(
        [sys.executable, "-c", "import sys; from pathlib import Path; "
         "from heli_cosim.cache import ensure; "
         "ensure(Path(sys.argv[1]), lambda p: p.write_bytes(b'whole'), Path.is_file)",
         str(target)], capture_output=True, text=True, timeout=60)
    assert other.returncode == 0, other.stderr
    assert target.read_bytes() == b"whole"
    assert cache.ensure(target, failing, lambda p: p.is_file()) == target  # now held here


RACER = """import sys, time
from pathlib import Path
from heli_cosim.cache import ensure
def make(path):
    time.sleep(1.0)
    path.write_bytes(b"whole")
ensure(Path(sys.argv[1]), make, Path.is_file)
print("holding", flush=True)
sys.stdin.read()              # holds the entry, as a Dask worker does, until told to go
"""


def test_processes_that_need_one_entry_at_once_all_get_it(tmp_path, monkeypatch):
    """Two workers of a campaign started on an empty cache need the same entry: one makes
    it and holds it for as long as it lives; the other, which waited while it was made,
    uses it (it waited for ever: the first campaign of a new user's machine hung)."""
    monkeypatch.setenv("HELI_COSIM_CACHE", str(tmp_path))
    target = tmp_path / "entry" / "lib.so"
    racers = [subprocess.Popen([sys.executable, "-c", RACER, str(target)],
                               stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
              for _ in range(3)]
    try:
        lines = [r.stdout.readline() for r in racers]     # (a hang: the test's timeout)
        assert lines == ["holding\n"] * 3
        assert target.read_bytes() == b"whole"
        assert not cache.clear()[0]                       # held by all three: kept
    finally:
        for r in racers:
            r.stdin.close()
            r.wait(timeout=60)
    assert cache.clear()[0][0].path == target             # let go: evicted
