"""Small figures built in code that several test files share."""

import iksolve as ik


def two_legs(root: ik.Joint, name: str = "legs") -> ik.Model:
    """Two legs on a `root` joint: a ball-joint hip and a hinge knee each, 0.45 m bones."""
    builder = ik.ModelBuilder(name)
    builder.add("root", root)
    for side, x in (("l", -0.2), ("r", 0.2)):
        builder.add(f"hip_{side}", ik.Ball(lower=-1.5, upper=1.5), parent="root",
                    offset=(x, 0, 0))
        builder.add(f"knee_{side}", ik.Hinge((1, 0, 0), lower=0, upper=2.5),
                    parent=f"hip_{side}", offset=(0, -0.45, 0))
        builder.add(f"foot_{side}", parent=f"knee_{side}", offset=(0, -0.45, 0))
    return builder.build()
