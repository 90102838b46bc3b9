"""The model: the paper's physics, and the params file that describes an actuator.

The NSEE's exact torque law (elastic_element), the linear SEA relations,
the describing functions and their inversion, the params loader (Table I's
units to SI, once), the budget that prices a build, and the names and
published values every layer agrees on. It imports nothing of the pipeline
outside this folder.
"""
