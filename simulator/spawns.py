"""Retakes spawn areas on de_dust2 (nav area ids), per bombsite and team.

Rationale: the offense (CT) spawns where the SPEC §6 offense routes to that site begin, so every
route is used; the defense (T) spawns on the hold spots of the SPEC §6 defense routes (the
published bot's named spots, e.g. "A car", "B car", "back platform", the doors box) and on the
site itself. For places named without ids, the largest areas of the place are used, since they
have room for a player. No spawn is one of the stuck areas of SPEC §2.
"""

SPAWNS = {
    "A": {
        # LongDoors, CTSpawn, ShortStairs: the starts of the three A offense routes
        "CT": (7684, 3653, 4167, 8823, 9020, 8821, 1384, 7543, 7555, 7566),
        # ARamp, A car, long corner, Pit, BombsiteA, ExtendedA
        "T": (4931, 4932, 1794, 1799, 4170, 5211, 4140, 1724, 1409, 8782, 1722),
    },
    "B": {
        # B doors (SPEC's area ids), MidDoors, Hole, UpperTunnel (SPEC's area ids)
        "CT": (9046, 9045, 9029, 9038, 8472, 8489, 8655, 8666, 1229, 1230, 1226),
        # B car, doors box, back platform, BombsiteB
        "T": (1642, 1911, 4010, 6813, 3734, 1640, 1350, 60),
    },
}
