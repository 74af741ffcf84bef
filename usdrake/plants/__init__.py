"""Plant builders: each adds a plant to a DiagramBuilder and returns the same named ports."""
