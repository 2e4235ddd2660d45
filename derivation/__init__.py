"""SymPy derivation of the paper's Section III (installed as kinegen.derivation)."""
