"""The vocabulary of the `.rsub` language, named once: keywords, functions, revolve options and
their words, units, export formats and the limits of section 4 of the contract.

The grammar (grammar/revsub.lark) spells the same words; tests/test_lang.py checks that the two
agree. This module imports nothing.
"""

from __future__ import annotations

#: reserved words of version 1: never a name (contract section 2)
KEYWORDS = frozenset(
    "units param let profile closed default tension sharp circle center radius points solid "
    "surface revolve segments levels poles ends limit export pi".split()
)
#: the callable functions, reserved too (contract section 3, "Expressions")
FUNCTIONS = frozenset(
    "sin cos tan asin acos atan atan2 sqrt abs min max floor ceil round exp log arc_tension".split()
)
#: statements, as a user writes them
STATEMENTS = ("units", "param", "let", "profile", "solid", "surface", "export", "group")
#: words of version 2 (contract section 7): keywords only where the grammar expects them, so a
#: version-1 model that uses one as a name keeps working
CONTEXTUAL = frozenset(
    "tolerance arc from to through svg path scale move range step group "  # 7.1, 7.4
    "angle shell rim rotate mirror around".split()  # revolve options and placements (7.3)
)
#: revolve options that take a number
NUMBER_OPTIONS = ("segments", "levels", "tolerance", "angle", "shell")
#: the rims of ``shell T rim WORD`` (the first is the default)
RIMS = ("flat", "round")
#: revolve options that take a word, with their words (the first is the default)
OPTION_WORDS = {
    "poles": ("pi", "interpolate"),
    "ends": ("interpolate", "extend"),
    "limit": ("on", "off"),
}
#: every revolve option, in the order the docs list them
OPTIONS = (*NUMBER_OPTIONS, *OPTION_WORDS)
UNITS = ("mm", "cm", "m", "in")
#: export file extensions and the format behind each
FORMATS = {
    ".stl": "stl",
    ".obj": "obj",
    ".ply": "ply",
    ".3mf": "3mf",
    ".glb": "glb",
    ".step": "step",
    ".stp": "step",
}

# -- limits (contract section 4) ---------------------------------------------------------------

#: files larger than this are refused before they are read: 2 MiB holds the 100,000 control
#: points of MAX_POINTS and parses in a few seconds (tests/test_resource_limits.py)
MAX_FILE_BYTES = 2 * 1024 * 1024
#: deepest nesting of parentheses accepted (the tree is only as deep as the parentheses)
MAX_NESTING = 200
#: most control points of one file, sharp points counted three times
MAX_POINTS = 100_000
MAX_LEVELS = 12
MAX_SEGMENTS = 100_000
MAX_CIRCLE_POINTS = 100_000
#: default triangle budget of a whole run (every result of the file together)
MAX_TRIANGLES = 5_000_000
#: default budget of bytes written by one run (``--max-bytes``): four exports of a result at
#: the default triangle budget, in any format
MAX_BYTES = 1024**3
#: default budget of files written by one run (``--max-files``)
MAX_FILES = 64
#: default budget of profile control points exported as smooth B-reps (``--max-step-points``):
#: the B-rep's cost is linear in them but large per point where tensions vary (1,000 points of
#: mixed tensions: a 3.7 s B-rep and its 0.4 s STEP; 3,000: 9.0 s and 0.9 s; 10,000: about
#: 25 s and 2.2 GB; benchmarks/brep_speed.py), so the default stays at what is quick
MAX_STEP_POINTS = 1_000
#: the default budgets of a whole ``revsub sweep`` (``--max-files``, ``--max-bytes``,
#: ``--max-triangles``; each variant also stays within the budgets of one run)
SWEEP_MAX_FILES = 10_000
SWEEP_MAX_BYTES = 16 * 1024**3
SWEEP_MAX_TRIANGLES = 500_000_000
#: most copies of one ``around`` (contract 7.3); the copies of nested ones multiply, and the
#: triangle budget bounds them all
MAX_AROUND = 10_000
