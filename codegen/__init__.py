"""seawalk codegen: URDF / NLP definitions -> CasADi SX -> flat Rust kernels.

Run as ``python3 -m codegen model --urdf urdf/c_runner.urdf --out generated/``
or ``python3 -m codegen nlp PROBLEM.py --out DIR``. Build-time only: the
generated Rust is committed, so ``cargo build`` needs no Python.
"""

GENERATOR_VERSION = "seawalk-codegen 0.1.0"
