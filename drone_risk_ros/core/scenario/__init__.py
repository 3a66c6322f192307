"""
The scenario: what one encounter is (the model), how it is read from files and checked.

The model's dataclasses, reading and merging YAML over the defaults, the checks with their
bounds (``limits``), the work limits and the output time grid.
"""
