"""The validation room: the backends compared with each other (crossval) and their step responses."""
