"""Mission schema, YAML loading with source positions, the compiler to
py_trees and the arbitration decorator."""
