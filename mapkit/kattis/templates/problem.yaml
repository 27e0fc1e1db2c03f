# The occupancy-grid mapping assignment as a Kattis problem (legacy problem format).
# Built by `python -m mapkit.shipping.kattis_build` from mapkit/kattis/templates/problem.yaml: edit that, not this copy.
type: scoring
author: Course staff
source: Occupancy-grid mapping assignment kit
license: educational
rights_owner: Course staff
uuid: 39a9ff35-6bb0-417b-8367-3231aea07a1d
# main.py reports each run; the validator scores it with the grader's rules and writes score.txt.
validation: custom score
keywords: robotics mapping occupancy-grid ray-tracing
limits:
  # MiB of address space, as the grader allows (mapkit.grader.config.AS_LIMIT_BYTES).
  memory: {{MEMORY_MIB}}
  # MiB of output: main.py's report of a graded case is at most {{LARGEST_ANSWER_MIB}} MiB.
  output: {{OUTPUT_MIB}}
  # The time limit is this many times the slowest accepted submission's time on a case
  # (the plain-Python model answer), the factor the grader uses (mapkit.grader.config.CPU_FACTOR).
  time_multiplier: {{TIME_MULTIPLIER}}
  time_safety_margin: 2
  validation_time: 60
