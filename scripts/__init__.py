"""Tools that make data for the kit: bag import and export, the LIDAR simulator, case generation."""

__all__ = [
    "bag2txt",
    "bag_writer",
    "case_dirs",
    "errors",
    "make_case",
    "make_noise_testcases",
    "make_testcases",
    "new_term",
    "procedural",
    "readme_pictures",
    "recording",
    "reference_changes",
    "simulate",
    "term_record",
]
