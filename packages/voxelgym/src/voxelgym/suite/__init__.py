"""Evolution Gym 2.0.0's 32 tasks, one :class:`~voxelgym.taskspec.Task` entry each.

Each module mirrors one of EvoGym's ``evogym/envs`` modules; every outcome function follows
its EvoGym step line by line (same operations in the same order, EvoGym's quirks included,
each written down in docs/physics.md §7). Importing this package fills
:data:`voxelgym.taskspec.TASKS`.
"""

from voxelgym.suite import (  # noqa: F401  (registration on import, in EvoGym's order)
    balance,
    climb,
    flip,
    jump,
    manipulate,
    multi_goal,
    shape,
    traverse,
    walk,
)
