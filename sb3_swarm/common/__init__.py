"""Pieces shared by the algorithms, the evaluation and the command line."""
