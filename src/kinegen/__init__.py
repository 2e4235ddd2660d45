"""kinegen: derivation and code generation for the 3-PRR + 3-RRS surgical robot."""
