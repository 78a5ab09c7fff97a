"""A vehicle run: the run object with its inputs, snapshots and outputs (`run`) and
the figures (`plotting`).
"""
