"""The two hint levels of the kit's student file: ``full`` as the repository has it, ``course`` rewritten.

The repository's ``mapping_assignment/mapping.py`` is the ``full`` one: its
docstrings explain ``update_map`` and ``inflate_map`` step by step, every
formula of the E level included (real solutions and the tests load that
file). ``course_hints`` makes the ``course`` one: the docstrings of those
two methods become the course's own wording of the tasks, followed by the
rules that cell-exact grading needs and the course's text leaves open
(``int()`` truncation, the strict range test, the bearing before its cosine
and sine, free cells before occupied ones, the disc of the inflation and the
row-major update, with what it holds when a scan changed nothing). Every
other line of the file is kept byte for byte.

>>> quotes = '"' * 3
>>> method = f"    def inflate_map(self, grid_map):\\n        {quotes}Steps.{quotes}\\n        return grid_map\\n"
>>> text = "class Mapping:\\n    def update_map(self, g, p, s):\\n        " + quotes + "x" + quotes + "\\n" + method
>>> "dx * dx + dy * dy <= self.radius * self.radius" in course_hints(text)
True
"""

from __future__ import annotations

import ast

from mapkit.student_kit.errors import StudentKitError

__all__ = ["COURSE_DOCSTRINGS", "HintsError", "course_hints"]

# The methods' docstrings at the course level, without the indentation of the file.
COURSE_DOCSTRINGS: dict[str, str] = {
    "update_map": """\
Updates the grid_map with the data from the laser scan and the pose.

1. For E: Update the grid_map with self.occupied_space.
   Return the updated grid_map.
2. For C: Update the grid_map with self.occupied_space and
   self.free_space. Use the raytracing function found in this file
   to calculate free space.
3. For C: You should also fill in the update (OccupancyGridUpdate())
   found at the bottom of this function. It should contain only the
   rectangle area of the grid_map which has been updated.
   Return both the updated grid_map and the update.

You should use self.occupied_space (for occupied space) and
self.free_space (for free space). You can use the function add_to_map
to be sure that you add values correctly to the map, and the function
is_in_bounds to check if a coordinate is inside the map.

Rules: your map is compared with the expected one cell for cell, and
these choices decide single cells.
    - Use beam i only if scan.range_min < scan.ranges[i] < scan.range_max
      (both strict); any other range is no return.
    - Compute the beam's bearing in the map frame first, the robot's yaw
      plus scan.angle_min + i * scan.angle_increment, and only then its
      cosine and sine.
    - Turn a point into a cell index with int() (truncation) of
      (coordinate - origin) / resolution, for x and for y.
    - C: mark the free cells of all the beams of a scan before any of
      its occupied cells.
    - C: update.data is the map inside the rectangle after the scan, in
      row-major order: row by row from (update.x, update.y), x running
      fastest. A scan that changed no cell may return the empty update
      (width and height 0, no data).

:type grid_map: GridMap
:type pose: PoseStamped
:type scan: LaserScan""",
    "inflate_map": """\
For C only!
Inflate the map with self.c_space assuming the robot
has a radius of self.radius.

Returns the inflated grid_map.

Inflating the grid_map means that for each self.occupied_space
you calculate and fill in self.c_space. Make sure to not overwrite
something that you do not want to.

You should use self.c_space (for C space, inflated space) and
self.radius (to know how much to inflate). You can use the function
add_to_map to be sure that you add values correctly to the map, and
the function is_in_bounds to check if a coordinate is inside the map.

Rule: your map is compared with the expected one cell for cell. The
robot's radius covers the disc of cells (x + dx, y + dy) with
dx * dx + dy * dy <= self.radius * self.radius around a cell (x, y).

:type grid_map: GridMap""",
}


class HintsError(StudentKitError):
    """The student file is not shaped as expected; the message names the file, the line and what to fix."""


def _method(tree: ast.Module, name: str, filename: str) -> ast.FunctionDef:
    for node in tree.body:
        if isinstance(node, ast.ClassDef) and node.name == "Mapping":
            for member in node.body:
                if isinstance(member, ast.FunctionDef) and member.name == name:
                    return member
    raise HintsError(f"{filename}: class Mapping has no method {name} to give the course's hints")


def course_hints(source: str, filename: str = "mapping_assignment/mapping.py") -> str:
    """``source`` (the student file) with the course-level docstrings of ``COURSE_DOCSTRINGS``."""
    tree = ast.parse(source, filename)
    lines = source.splitlines(keepends=True)
    # From the last method up, so the line numbers of the ones above stay right.
    methods = sorted((_method(tree, name, filename) for name in COURSE_DOCSTRINGS), key=lambda m: -m.lineno)
    for method in methods:
        first = method.body[0]
        if ast.get_docstring(method) is None or first.end_lineno is None:
            raise HintsError(f"{filename}:{method.lineno}: {method.name} has no docstring to replace")
        indent = " " * first.col_offset
        text = COURSE_DOCSTRINGS[method.name].splitlines()
        body = [f'{indent}"""{text[0]}\n', *(f"{indent}{line}".rstrip() + "\n" for line in text[1:]), f'{indent}"""\n']
        lines[first.lineno - 1 : first.end_lineno] = body
    result = "".join(lines)
    new_tree = ast.parse(result, filename)
    for name, wanted in COURSE_DOCSTRINGS.items():
        if ast.get_docstring(_method(new_tree, name, filename)) != wanted:
            raise HintsError(f"{filename}: the course docstring of {name} did not come out as written")
    return result
