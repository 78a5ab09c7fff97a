"""Small helpers every layer may use and that use none: where the data files
are (`_paths`).
"""
