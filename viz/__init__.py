"""rayviz viewer and exporter (reads raycaster traces; never changes the model)."""
