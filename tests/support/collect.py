"""The results of run_cases gathered, for tests that look at each run: run_cases itself
keeps none (a campaign hands each to its journal as it finishes); and the rows a
campaign's table on disk holds so far (rows_in)."""
from heli_cosim.campaigns.cluster import run_cases


def collected(client, cases, fmus, settings, **options):
    """[(row, trajectory, seconds)] of every case, in run order."""
    results = []
    run_cases(client, cases, fmus, settings, progress=False, on_result=results.append,
              **options)
    return sorted(results, key=lambda result: result[0]["run"])


def rows_in(path):
    if not path.is_file():
        return []
    with open(path, newline="") as f:
        return [line for line in f.read().splitlines(keepends=True) if line.endswith("\n")][1:]
