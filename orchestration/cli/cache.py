"""``heli-cosim cache``: what the per-user cache holds (each entry's size, last use and
whether a process holds it), and its pruning to the size limit or its clearing; entries
in use are never removed (cache.py)."""
import time

from ..cache import CACHE_VARIABLE, SIZE_VARIABLE, cache_dir, clear, config_file, entries, \
    parse_size, prune, size_limit


def _size(n):
    for unit in ("B", "KiB", "MiB", "GiB"):
        if n < 1024 or unit == "GiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024


def _listed(found, folder):
    for e in found:
        used = time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(e.used))
        state = "in use" if e.held else ""
        print(f"  {_size(e.size):>10s}  {used}  {state:6s}  {e.path.relative_to(folder)}")


def cmd_cache(args):
    folder = cache_dir()
    limit = parse_size(args.max_size, "--max-size") if args.max_size else size_limit()
    if args.clear:
        evicted, kept = clear()
        print(f"{folder}: {len(evicted)} entries removed ({_size(sum(e.size for e in evicted))}"
              f"), {len(kept)} kept in use")
        return 0
    if args.prune:
        evicted = prune(limit)
        print(f"{folder}: {len(evicted)} entries removed "
              f"({_size(sum(e.size for e in evicted))}), to at most {_size(limit)}")
        return 0
    found = entries()
    total = sum(e.size for e in found)
    print(f"{folder} ({CACHE_VARIABLE}, or [cache] path in {config_file()}): "
          f"{len(found)} entries, {_size(total)} of at most {_size(limit)} "
          f"({SIZE_VARIABLE}, or [cache] size)")
    _listed(found, folder)
    return 0


def add_parser(sub):
    c = sub.add_parser("cache", help="list the per-user cache's entries (size, last use, in "
                       "use), or prune it to its size limit, or clear it")
    what = c.add_mutually_exclusive_group()
    what.add_argument("--prune", action="store_true", help="remove the least recently used "
                      "entries not in use until the cache holds at most its limit")
    what.add_argument("--clear", action="store_true", help="remove every entry not in use")
    c.add_argument("--max-size", metavar="SIZE", help="with --prune: this limit instead of "
                   "the configured one (K, M, G, T)")
    c.set_defaults(run=cmd_cache)
