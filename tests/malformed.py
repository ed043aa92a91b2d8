"""Malformed inputs, shared by the tests that feed them to the library and to the CLI.

Each table row is one mistake a user makes, with what the error must name.
"""

#: A controller file's states as the study's: tests append a ``[parameters]`` table to it
#: (malformed ones, and good ones that set a run's numbers).
STUDY_STATES = """
[states.exploring]
behaviours = [{ name = "ballistic" }]
[states.biased_exploration]
behaviours = [{ name = "ballistic" }]
[states.returning]
gain = 0.1
behaviours = [{ name = "phototaxis", weight = 0.5 },
              { name = "tangential_avoidance", weight = 0.5 }]
"""

# (arena file text, dotted key, offending value as it appears in the message)
ARENA_FILES = [
    # (file text, dotted key, offending value as it appears in the message)
    ("sise = 1", "sise", "arena, base"),
    ("[arena]\nsise = [4, 4]", "arena.sise", "did you mean 'size'"),
    ("arena = 3", "arena", "3"),
    ("name = 3", "name", "3"),
    ('[arena]\nwall_thickness = "thin"', "arena.wall_thickness", "'thin'"),
    ("[arena]\nwall_thickness = nan", "arena.wall_thickness", "nan"),
    ("[arena]\nsize = [4]", "arena.size", "[4]"),
    ('[arena]\nsize = [4, "4"]', "arena.size", "[4, '4']"),
    ("[arena]\nsize = [4, -1]", "arena.size", "[4, -1]"),
    ("[arena]\nwall_centre = [2.0, 1.9]", "arena.wall_centre", "[2.0, 1.9]"),
    ("[arena]\nsize = [0.1, 0.1]", "arena.size", "[0.1, 0.1]"),
    ("[base]\nradius = true", "base.radius", "True"),
    ("[base]\nradius = 0", "base.radius", "0"),
    ("[base]\nradius = 2.0", "base.radius", "2.0"),
    ("[base]\ncentre = [1.5, 0.0]", "base.centre", "[1.5, 0.0]"),
    ("[base]\nvertices = [[0, 0], [3, 0], [0, 1]]", "base.vertices", "[[0, 0], [3, 0], [0, 1]]"),
    ("[base]\nvertices = [[0, 0], [1, 0], [0, 1]]\nradius = 0.5", "base.radius", "0.5"),
    ("lights = []", "lights", "[]"),
    ("[lights]\nposition = [0, 0]", "lights", "{'position': [0, 0]}"),
    ("[[lights]]\nposition = [3.0, 0.0]", "lights[0].position", "[3.0, 0.0]"),
    ("[[lights]]\nintensity = -1", "lights[0].intensity", "-1"),
    ("[[lights]]\ncolour = 'red'", "lights[0].colour", "height, intensity"),
    (
        "[[obstacles]]\nvertices = [[1.8, 0], [2.5, 0], [2.5, 0.5]]",
        "obstacles[0].vertices",
        "[[1.8, 0], [2.5, 0], [2.5, 0.5]]",
    ),
    (
        "[[obstacles]]\nvertices = [[0, 0], [1, 1], [1, 0], [0, 1]]",
        "obstacles[0].vertices",
        "[[0, 0], [1, 1], [1, 0], [0, 1]]",
    ),
    ("[[obstacles]]\nvertices = [[0, 0], [1, 1]]", "obstacles[0].vertices", "[[0, 0], [1, 1]]"),
    ("[[obstacles]]\ncentre = [0, 0]", "obstacles[0]", "{'centre': [0, 0]}"),
    ("[[obstacles]]\ncentre = [0, 0]\nsize = [0.2, 0]", "obstacles[0].size", "[0.2, 0]"),
    ('[landmarks]\nlayout = "line"', "landmarks.layout", "'line'"),
    ('[landmarks]\nlayout = "randm"', "landmarks.layout", "did you mean 'random'"),
    ('[landmarks]\nlayout = "explicit"', "landmarks.positions", "positions = [[x, y], ...]"),
    (
        '[landmarks]\nlayout = "explicit"\npositions = [[0.0, 1.9]]',
        "landmarks.positions[0]",
        "[0.0, 1.9]",
    ),
    (
        '[landmarks]\nlayout = "explicit"\npositions = [[1.8, 0.0]]',
        "landmarks.positions[0]",
        "[1.8, 0.0]",
    ),
    (
        '[landmarks]\nlayout = "explicit"\npositions = [[1, 1], [1.1, 1]]',
        "landmarks.positions[1]",
        "[1.1, 1]",
    ),
    (
        '[landmarks]\nlayout = "explicit"\npositions = [[1, 1]]\n'
        "[[obstacles]]\ncentre = [1.1, 1]\nsize = [0.2, 0.2]",
        "landmarks.positions[0]",
        "[1, 1]",
    ),
    (
        '[landmarks]\nlayout = "explicit"\npositions = [[1, 1], "x"]',
        "landmarks.positions[1]",
        "'x'",
    ),
    ("[landmarks]\ndistance = 1.9", "landmarks.distance", "1.9"),
    ('[landmarks]\nlayout = "random"\ndistance = 1.0', "landmarks.distance", "1.0"),
    ('[landmarks]\nlayout = "side"\nmin_separation = 0.5', "landmarks.min_separation", "0.5"),
    ('[landmarks]\nlayout = "cardinal"\ncount = 3', "landmarks.count", "3"),
    ('[landmarks]\nlayout = "random"\ncount = 0', "landmarks.count", "0"),
    ('[landmarks]\nlayout = "random"\nmin_separation = -0.1', "landmarks.min_separation", "-0.1"),
    ("[landmarks]\nradius = -0.085", "landmarks.radius", "-0.085"),
    ('[landmarks]\nlayout = "random"\ncount = 1000', "landmarks.count", "1000"),
    (
        "[arena]\nsize = [1.0, 1.0]\n[base]\nradius = 0.1\n[start]\nhalf_size = [0.2, 0.2]",
        "landmarks.layout",
        "'side'",
    ),
    ("[boxes]\ncount = -3", "boxes.count", "-3"),
    ("[boxes]\ncount = 2.5", "boxes.count", "2.5"),
    ("[boxes]\nsize = [0.2]", "boxes.size", "[0.2]"),
    ("[start]\nhalf_size = [2.0, 2.0]", "start.half_size", "[2.0, 2.0]"),
    ("[start]\ncentre = [1.5, 1.5]", "start.centre", "[1.5, 1.5]"),
    ("[start]\nhalf_size = [0.7, 0]", "start.half_size", "[0.7, 0]"),
]
