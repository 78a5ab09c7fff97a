"""The command line: ``twt <command>`` (`cli`).
"""
