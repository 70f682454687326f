"""hab.score: the forecast score (the paper's Section 3).

`algorithm` holds the pure algorithm (columns, windows, an episode's score); `tables` the stage
around it (a month's samples, Tables 3-4 and their files).

May import: hab.winds, hab.sources, hab.core.
"""
