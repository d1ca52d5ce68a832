//! Registry of generated NLPs (written by `python3 -m codegen nlp`).
