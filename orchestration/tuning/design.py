"""What a tuning varies and the structure it keeps: the design variables (controller
parameters, log-scaled within bounds around a start) and the paper's conditions on them,
which every candidate meets before it is flown (docs/tuning.md):

* Remark 5: each nominal loop s^2 + k2 s + k1 Hurwitz, i.e. k1 > 0 and k2 > 0;
* Lemma 1: f_i >= r g_i > 0 for each compensator (i = e, p, t), r the ratio;
* Lemma 2: the pitch compensator faster than the travel one, min(f_p, g_p) >= s max(f_t, g_t),
  s the separation.

In the logarithms of the gains every condition is a half-space, so a candidate outside
them is projected back (``repaired``): the optimizer's samples are all flyable plants of
the theory, not penalised afterwards.
"""
import math
from dataclasses import dataclass

import numpy as np

from ..errors import UsageError, did_you_mean

ATTITUDE = ("k_e1", "k_e2", "k_p1", "k_p2", "f_e", "g_e", "f_p", "g_p")
POSITION = ("k_t1", "k_t2", "f_t", "g_t")
OWNER = {**{n: "attitude_ctrl" for n in ATTITUDE}, **{n: "position_ctrl" for n in POSITION}}
GAINS = ATTITUDE + POSITION
LOOPS = {"elevation": ("k_e1", "k_e2"), "pitch": ("k_p1", "k_p2"), "travel": ("k_t1", "k_t2")}
COMPENSATORS = {"elevation": ("f_e", "g_e"), "pitch": ("f_p", "g_p"), "travel": ("f_t", "g_t")}
RATIO = 5.0          # the paper's f/g: f_e/g_e = f_p/g_p = 25/5, f_t/g_t = 1/0.2
SEPARATION = 5.0     # the paper's min(f_p, g_p) / max(f_t, g_t) = 5/1
WIDTH = 10.0         # default bounds: start / 10 .. start x 10
SLACK = 1e-9         # relative: a condition met to rounding is met


@dataclass(frozen=True)
class Variable:
    """One design variable: ``component.name``, its start value and bounds (> 0)."""
    component: str
    name: str
    start: float
    low: float
    high: float

    @property
    def key(self):
        return f"{self.component}.{self.name}"


@dataclass(frozen=True)
class Design:
    """The variables tuned, the gains held at their values (``fixed``: name -> value), and
    the ratio r and separation s of Lemmas 1-2. Points of the search are unit vectors:
    x_i = log(v_i / low_i) / log(high_i / low_i)."""
    variables: tuple
    fixed: tuple                 # ((name, value), ...): the gains not tuned
    ratio: float = RATIO
    separation: float = SEPARATION

    @property
    def names(self):
        return [v.name for v in self.variables]

    def start(self):
        return self.unit({v.name: v.start for v in self.variables})

    def unit(self, values):
        return np.array([math.log(values[v.name] / v.low) / math.log(v.high / v.low)
                         for v in self.variables])

    def values(self, x):
        """The gains (every one, tuned and fixed) of the unit point ``x``."""
        x = np.clip(np.asarray(x, dtype=float), 0.0, 1.0)
        out = dict(self.fixed)
        for v, xi in zip(self.variables, x):
            out[v.name] = float(v.low * (v.high / v.low) ** xi)
        return out

    def parameters(self, gains):
        """{component: {name: value}} of the tuned gains, to set in the controllers."""
        out = {}
        for v in self.variables:
            out.setdefault(v.component, {})[v.name] = gains[v.name]
        return out

    def violations(self, gains):
        """The conditions ``gains`` break, each in words (empty: all met)."""
        r, s = self.ratio, self.separation
        broken = []
        for loop, (k1, k2) in LOOPS.items():
            for k in (k1, k2):
                if not gains[k] > 0:
                    broken.append(f"Remark 5: the nominal {loop} loop is not Hurwitz "
                                  f"({k} = {gains[k]:g}, needs > 0)")
        for channel, (f, g) in COMPENSATORS.items():
            if not gains[g] > 0:
                broken.append(f"Lemma 1: {g} = {gains[g]:g}, needs > 0")
            elif gains[f] < r * gains[g] * (1 - SLACK):
                broken.append(f"Lemma 1: {f} = {gains[f]:g} < r {g} = {r:g} x "
                              f"{gains[g]:g} ({channel})")
        slow = max(gains["f_t"], gains["g_t"])
        fast = min(gains["f_p"], gains["g_p"])
        if fast < s * slow * (1 - SLACK):
            broken.append(f"Lemma 2: min(f_p, g_p) = {fast:g} < s max(f_t, g_t) = "
                          f"{s:g} x {slow:g} (the pitch compensator must be the faster)")
        return broken

    def _halfspaces(self):
        """The conditions as rows (a, b) of a . log(gains) >= b over the tuned variables
        (a fixed gain's logarithm moved into b); those with no tuned gain are left out
        (the start check names them). Lemma 2 is min/max: written for f_p >= f_t ... all
        four pairs (fast in {f_p, g_p}, slow in {f_t, g_t})."""
        index = {v.name: i for i, v in enumerate(self.variables)}
        fixed = dict(self.fixed)
        pairs = [(f, g, math.log(self.ratio)) for f, g in COMPENSATORS.values()]
        pairs += [(fast, slow, math.log(self.separation)) for fast in ("f_p", "g_p")
                  for slow in ("f_t", "g_t")]
        rows = []
        for big, small, bound in pairs:                  # log big - log small >= bound
            a = np.zeros(len(self.variables))
            b = bound
            for name, sign in ((big, 1.0), (small, -1.0)):
                if name in index:
                    a[index[name]] += sign
                else:
                    b -= sign * math.log(fixed[name])
            if a.any():
                rows.append((a, b))
        return rows

    def repaired(self, x, sweeps=200):
        """(the unit point nearest ``x`` that meets the conditions, found by alternating
        projections in the gains' logarithms within the bounds; None where the bounds
        leave no such point)."""
        lows = np.array([math.log(v.low) for v in self.variables])
        highs = np.array([math.log(v.high) for v in self.variables])
        y = lows + np.clip(np.asarray(x, dtype=float), 0, 1) * (highs - lows)
        rows = self._halfspaces()
        for _ in range(sweeps):
            for a, b in rows:
                short = b - a @ y
                if short > 0:                        # onto the half-space, a hair inside
                    y = y + a * (short + 1e-10) / (a @ a)
            y = np.clip(y, lows, highs)
            if all(a @ y >= b - 1e-10 for a, b in rows):
                x = (y - lows) / (highs - lows)
                return x if not self.violations(self.values(x)) else None
        return None


def design_of(starts, tune=None, fix=(), bounds=None, ratio=RATIO, separation=SEPARATION,
              width=WIDTH):
    """The Design of the controllers' gains ``starts`` (name -> start value: the paper's,
    or what the run sets); ``tune``: the names tuned (default every gain but ``fix``);
    ``bounds``: name -> (low, high) (default start / width .. start x width). Bad names,
    inverted bounds, a start outside its bounds or outside the paper's conditions: one
    UsageError naming it, before any run."""
    for name in list(tune or ()) + list(fix):
        if name not in GAINS:
            raise UsageError(f"design variable '{name}': the controllers have no such gain; "
                             f"the gains are {' '.join(GAINS)}{did_you_mean(name, GAINS)}")
    for name in bounds or {}:
        if name not in GAINS:
            raise UsageError(f"--bounds {name}: no such gain{did_you_mean(name, GAINS)}")
    if not ratio >= 1:
        raise UsageError(f"--ratio must be at least 1 (Lemma 1: f >> g), got {ratio:g}")
    if not separation >= 1:
        raise UsageError(f"--separation must be at least 1 (Lemma 2: pitch faster than "
                         f"travel), got {separation:g}")
    tuned = [n for n in (tune or GAINS) if n not in set(fix)]
    if not tuned:
        raise UsageError("no design variable left to tune (every gain fixed)")
    variables = []
    for name in tuned:
        start = float(starts[name])
        if not start > 0:
            raise UsageError(f"{OWNER[name]}.{name}: start value {start:g} is not positive "
                             f"(the gains are log-scaled: Remark 5 and Lemma 1 need > 0)")
        low, high = (bounds or {}).get(name, (start / width, start * width))
        if not 0 < low < high:
            raise UsageError(f"--bounds {name}={low:g}:{high:g}: needs 0 < low < high")
        if not low <= start <= high:
            raise UsageError(f"{OWNER[name]}.{name}: start value {start:g} outside its bounds "
                             f"[{low:g}, {high:g}]")
        variables.append(Variable(OWNER[name], name, start, float(low), float(high)))
    fixed = tuple((n, float(starts[n])) for n in GAINS if n not in tuned)
    design = Design(tuple(variables), fixed, float(ratio), float(separation))
    broken = design.violations(design.values(design.start()))
    if broken:
        raise UsageError(f"the start point breaks the paper's conditions: {broken[0]}"
                         + (f" (and {len(broken) - 1} more)" if len(broken) > 1 else ""))
    return design


def range_text(text, option, form, example, dotted=False):
    """(name, low, high) of one NAME=LOW:HIGH text of ``option`` (``dotted``: a NAME of
    the form COMPONENT.VARIABLE); one UsageError showing ``form`` and ``example`` where it
    is not one."""
    name, sep, rest = str(text).partition("=")
    low, sep2, high = rest.partition(":")
    component, dot, variable = name.strip().partition(".")
    try:
        if not (sep and sep2 and name.strip()) or dotted and not (dot and component and
                                                                  variable):
            raise ValueError
        return name.strip(), float(low), float(high)
    except ValueError:
        raise UsageError(f"{option} {text}: expected {form}, e.g. {example}") from None


def parse_bounds(texts):
    """--bounds NAME=LOW:HIGH texts -> {name: (low, high)}."""
    out = {}
    for text in texts or ():
        name, low, high = range_text(text, "--bounds", "NAME=LOW:HIGH", "k_t1=0.1:5")
        out[name] = (low, high)
    return out
