"""A course-API ``mapping.py`` that does nothing: the bench's measure of a run's fixed cost.

Never imported by the bench: ``bench.sandbox_startup`` hands this file to the
sandbox as a submission. It writes no cell and returns every map as it got it,
so a run of it is the sandbox's own work (the child's start, its settings,
``hello``, one empty frame per scan, ``done`` with the inflated map, the
teardown) and next to nothing of the submission's.
"""

from local.map_msgs import OccupancyGridUpdate


class Mapping:
    def __init__(self, unknown_space, free_space, c_space, occupied_space, radius, optional=None):
        self.radius = radius

    def update_map(self, grid_map, pose, scan):
        update = OccupancyGridUpdate()
        update.x = 0
        update.y = 0
        update.width = 0
        update.height = 0
        update.data = []
        return grid_map, update

    def inflate_map(self, grid_map):
        return grid_map
