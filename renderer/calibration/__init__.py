"""`renderer calibrate`: the reference's rules for a lavapipe generation that was not measured.

search.py renders the probes and searches the rule switches; cli.py is the command. Nothing is imported
here, so that building the command line stays cheap.
"""
