"""The ``--ros`` script's ``sitecustomize`` (see sitecustomize.py); not imported by the kit."""
