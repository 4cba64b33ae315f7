"""Parameter schemas of the nodes and their typed configs (see :mod:`.schema`)."""
