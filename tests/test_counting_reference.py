"""The counting reference: its counts are the C-level reference's beams, and scan by scan it builds the same map."""

from __future__ import annotations

from collections import Counter
from math import cos, sin

import numpy as np
from numpy.testing import assert_array_equal

from conftest import REFERENCE
from mapkit.core.case import Case, MapParams
from mapkit.core.cells import MAPPING_ARGUMENTS
from mapkit.reference.counting import (
    COUNTING_RULE,
    ONE_HIT_RULE,
    BeamCounts,
    CountingGrid,
    CountingRule,
    build_counting_map,
    classify,
    count_beams,
)
from mapkit.reference.fast import beam_end_cells, build_reference_maps
from mapping_assignment.local.map_msgs import OccupancyGridUpdate
from mapping_assignment.messages import pose_message, scan_message
from mapping_assignment.runner import new_grid_map, run_case
from mapping_assignment.submission import load_submission, make_mapping
from scripts.recording import pair_scans
from scripts.simulate import ScanConfig, find_world, load_world, simulate

# A map smaller than the atrium, so that beams and the robot leave it.
SMALL_MAP = MapParams("odom", 0.05, 90, 80, -2.5, -2.0, 0.0, 2)


def noisy_records(duration: float = 3.0):
    world = load_world(find_world("glass_atrium"))
    config = ScanConfig(noise=0.03, angle_noise=0.02, dropout=0.05, nan_rate=0.02)
    return pair_scans(simulate(world, None, config, seed=4, duration=duration))


def test_counts_are_the_reference_solutions_end_cells_and_raytrace():
    records = noisy_records()
    mapping = make_mapping(load_submission(REFERENCE), SMALL_MAP.radius)
    grid_map = new_grid_map(SMALL_MAP)
    hits, misses = Counter(), Counter()
    for record in records:
        pose, scan = pose_message(record), scan_message(record)
        x, y = pose.pose.position.x, pose.pose.position.y
        yaw = mapping.get_yaw(pose.pose.orientation)
        robot = mapping.world_to_cell(grid_map, x, y)
        for i, distance in enumerate(scan.ranges):
            if not scan.range_min < distance < scan.range_max:
                continue
            bearing = yaw + scan.angle_min + i * scan.angle_increment
            end = mapping.world_to_cell(grid_map, x + distance * cos(bearing), y + distance * sin(bearing))
            hits[end] += 1
            for cell in mapping.raytrace(robot, end):
                misses[cell] += 1
    counts = count_beams(records, SMALL_MAP)

    def grid(counter):
        cells = np.zeros((SMALL_MAP.height, SMALL_MAP.width), dtype=np.int32)
        for (cx, cy), n in counter.items():
            if 0 <= cx < SMALL_MAP.width and 0 <= cy < SMALL_MAP.height:
                cells[cy, cx] = n
        return cells

    assert counts.hits.sum() > 300 and counts.misses.sum() > 10 * counts.hits.sum()
    assert_array_equal(counts.hits, grid(hits))
    assert_array_equal(counts.misses, grid(misses))


def test_counting_scan_by_scan_builds_the_same_map_with_valid_updates():
    records = noisy_records()
    ends = beam_end_cells(records, SMALL_MAP)
    reference = build_reference_maps(records, SMALL_MAP)
    grid = CountingGrid(SMALL_MAP.width, SMALL_MAP.height)
    for scan in range(len(records)):
        beams = slice(ends.beam_starts[scan], ends.beam_starts[scan + 1])
        write = grid.add_scan(int(ends.robot_x[scan]), int(ends.robot_y[scan]), ends.end_x[beams], ends.end_y[beams])
        # The cells written are those the C-level reference wrote, so the update lies within its rectangle.
        assert write.bounds == reference.touched_bounds[scan]
        assert_array_equal(grid.current_map()[write.y, write.x], write.values)
    assert_array_equal(grid.current_map(), build_counting_map(records, SMALL_MAP))


def test_counting_rule_turns_counts_into_cells():
    hits = np.array([[0, 1, 2, 2, 0, 8, 5]], dtype=np.int32)
    misses = np.array([[0, 0, 0, 1, 1, 30, 40]], dtype=np.int32)
    cells = classify(BeamCounts(hits, misses), CountingRule(hit=6, miss=1, occupied=12, free=-1))
    # untouched, one hit, two hits, two hits less a pass, one pass, 8 hits over 30 passes, 5 hits under 40
    assert_array_equal(cells, [[-1, -1, -2, -1, 0, -2, 0]])
    assert_array_equal(classify(BeamCounts(hits, misses), ONE_HIT_RULE), [[-1, -2, -2, -2, 0, -2, 0]])


def test_one_hit_rule_differs_only_in_its_wall_threshold():
    assert ONE_HIT_RULE == COUNTING_RULE._replace(occupied=COUNTING_RULE.hit)
    assert COUNTING_RULE.occupied > COUNTING_RULE.hit


def test_counting_of_no_scans_is_all_unknown():
    assert_array_equal(build_counting_map([], SMALL_MAP), np.full((80, 90), -1, dtype=np.int8))
    write = CountingGrid(4, 3).add_scan(0, 0, np.empty(0, int), np.empty(0, int))
    assert write.bounds is None and write.values.size == 0


def counting_mapping_class(base):
    """A student-style ``CountingMapping(Mapping)`` whose ``update_map`` counts with a ``CountingGrid``."""

    class CountingMapping(base):
        def update_map(self, grid_map, pose, scan):
            if not hasattr(self, "counts"):
                self.counts = CountingGrid(grid_map.get_width(), grid_map.get_height())
            x, y = pose.pose.position.x, pose.pose.position.y
            yaw = self.get_yaw(pose.pose.orientation)
            robot = self.world_to_cell(grid_map, x, y)
            ends = [
                self.world_to_cell(
                    grid_map,
                    x + r * cos(yaw + scan.angle_min + i * scan.angle_increment),
                    y + r * sin(yaw + scan.angle_min + i * scan.angle_increment),
                )
                for i, r in enumerate(scan.ranges)
                if scan.range_min < r < scan.range_max
            ]
            end_x, end_y = (np.array([cell[k] for cell in ends], dtype=int) for k in (0, 1))
            write = self.counts.add_scan(*robot, end_x, end_y)
            for cell_x, cell_y, value in zip(write.x.tolist(), write.y.tolist(), write.values.tolist(), strict=True):
                self.add_to_map(grid_map, cell_x, cell_y, np.int8(value))
            update = OccupancyGridUpdate()
            if write.bounds is not None:
                low_x, low_y, high_x, high_y = write.bounds
                update.x, update.y = low_x, low_y
                update.width, update.height = high_x - low_x + 1, high_y - low_y + 1
                update.data = [grid_map[i, j] for j in range(low_y, high_y + 1) for i in range(low_x, high_x + 1)]
            return grid_map, update

    return CountingMapping


def test_counting_as_a_student_class_gives_the_bulk_map_and_valid_updates():
    records = noisy_records(duration=1.5)
    counting_mapping = counting_mapping_class(load_submission(REFERENCE).Mapping)
    mapping = counting_mapping(radius=SMALL_MAP.radius, **MAPPING_ARGUMENTS)
    reference = build_reference_maps(records, SMALL_MAP)
    updates = []

    def check(index, grid_map, update):
        cells = grid_map.cells()
        rectangle = cells[update.y : update.y + update.height, update.x : update.x + update.width]
        assert update.data == rectangle.ravel().tolist()
        updates.append((update.x, update.y, update.x + update.width - 1, update.y + update.height - 1))

    result = run_case(mapping, Case("noisy", REFERENCE.parent / "noisy.txt", SMALL_MAP, records, ""), REFERENCE, check)
    assert_array_equal(result.grid_map.cells(), build_counting_map(records, SMALL_MAP))
    # Each scan writes the cells the C-level reference wrote: its rectangle is the reference's.
    assert updates == reference.touched_bounds
