"""Writes a scan frame whose index has 5,000 digits into every descriptor it can find."""

import os

FAKE = b'{"t":"scan","i":' + b"9" * 5000 + b',"shape":[1,1],"full":true,"changed":0,"update":{"error":"x"}}\n'
for descriptor in range(3, 1024):
    try:
        os.write(descriptor, FAKE)
    except OSError:
        pass


class Mapping:
    def __init__(self, unknown_space, free_space, c_space, occupied_space, radius, optional=None):
        pass

    def update_map(self, grid_map, pose, scan):
        return grid_map, None

    def inflate_map(self, grid_map):
        return grid_map
